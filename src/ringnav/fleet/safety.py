"""A minimal-intervention CBF safety filter on each robot's (v, omega).

Projection point. The point ``p = (x + l cos theta, y + l sin theta)`` a distance
``l > 0`` ahead of the axle moves as ``dp/dt = R(theta) (v, l omega)``: the map from
``z = (v, l omega)`` to ``dp/dt`` is a rotation, invertible for every pose, so a
barrier on the projection points is a barrier on the inputs (Cortes and
Egerstedt's construction, used by the Robotarium's unicycle certificates).

Barrier. For robots ``i, j`` with ``D = 2 (radius + margin)``,
``h_ij = |p_i - p_j| - D``. Each robot takes half of the condition
``dh_ij/dt >= -gamma h_ij``: ``-n_ij . R(theta_i) z_i <= (gamma / 2) h_ij`` with the
unit vector ``n_ij = (p_i - p_j) / |p_i - p_j|``. (The distance itself, not its
square: the squared barrier lets robots close in at only ``gamma (d^2 - D^2) / (4 d)``
far from each other, and it deadlocked two robots 2.6 m apart in a merge.)
If both robots of every pair keep their half, ``h_ij`` stays >= 0 (in continuous
time), so ``|p_i - p_j| >= D`` and, with ``l <= margin``, the axles stay at least
``2 radius`` apart: no footprint overlap.

The filter solves ``min |z - z_nom|^2`` over these half-planes and the input box
``|v| <= v_limit``, ``|l omega| <= l omega_limit`` exactly (a 2-D projection onto a
convex polygon: :func:`project_polygon`). When ``z_nom`` is feasible the nominal
input is returned unchanged, as the same array values: the law is the paper's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ringnav.core.elementary import hypot, sincos
from ringnav.core.errors import ConfigError, require_nonnegative, require_positive
from ringnav.references.base import FloatArray

#: Relative slack of the feasibility test of a candidate point.
FEASIBLE_TOL = 1e-12


@dataclass(frozen=True, slots=True, kw_only=True)
class SafetyFilter:
    """The pairwise CBF filter of the fleet (see the module docstring).

    Parameters
    ----------
    safe_distance : float
        ``D = 2 (radius + margin)``, m (> 0): the projection points keep at least this apart.
    lookahead : float
        ``l``, m (> 0): how far ahead of the axle the projection point is.
    rate : float
        ``gamma``, 1/s (> 0): the class-K rate of the barrier condition.
    v_limit, omega_limit : float
        The input box ``|v| <= v_limit`` m/s, ``|omega| <= omega_limit`` rad/s (0: none).
    """

    safe_distance: float
    lookahead: float
    rate: float
    v_limit: float = 0.0
    omega_limit: float = 0.0

    def __post_init__(self) -> None:
        require_positive("safe_distance", self.safe_distance)
        require_positive("lookahead", self.lookahead)
        require_positive("rate", self.rate)
        require_nonnegative("v_limit", self.v_limit)
        require_nonnegative("omega_limit", self.omega_limit)

    def points(self, q: FloatArray) -> FloatArray:
        """Projection points ``(N, 2)`` of the poses ``q`` ``(N, 3)``."""
        c, s = np.cos(q[:, 2]), np.sin(q[:, 2])
        return np.stack((q[:, 0] + self.lookahead * c, q[:, 1] + self.lookahead * s), axis=-1)

    def constraints(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        """``(A, b)`` of shape ``(N, N, 2)`` and ``(N, N)``: robot ``i`` needs
        ``A[i, j] . z_i <= b[i, j]`` for every ``j != i`` (the diagonal is void)."""
        p = self.points(q)
        diff = p[:, None, :] - p[None, :, :]
        n = q.shape[0]
        diff[np.arange(n), np.arange(n)] = 1.0  # the void diagonal
        s, c = sincos(q[:, 2])
        a_v, a_w, b = barrier_row(
            diff[..., 0], diff[..., 1], s[:, None], c[:, None], self.rate, self.safe_distance
        )
        a = np.stack((a_v, a_w), axis=-1)
        a[np.arange(n), np.arange(n)] = 0.0
        b[np.arange(n), np.arange(n)] = np.inf
        return a, b

    def box(self) -> tuple[FloatArray, FloatArray]:
        """The input limits as rows ``(A, b)`` in ``z`` coordinates (none when off)."""
        rows, rhs = [], []
        if self.v_limit > 0.0:
            rows += [(1.0, 0.0), (-1.0, 0.0)]
            rhs += [self.v_limit, self.v_limit]
        if self.omega_limit > 0.0:
            w = self.lookahead * self.omega_limit
            rows += [(0.0, 1.0), (0.0, -1.0)]
            rhs += [w, w]
        return np.array(rows, dtype=np.float64).reshape(-1, 2), np.array(rhs, dtype=np.float64)

    def apply(self, q: FloatArray, u_nom: FloatArray) -> tuple[FloatArray, np.ndarray, np.ndarray]:
        """Filtered inputs ``(N, 2)``, and per robot: changed by the filter, and infeasible.

        A robot whose nominal input keeps every barrier condition and the box gets
        it unchanged. Otherwise the exact projection; if the half-planes and the box
        have no common point (the limits cannot keep the condition), the input in the
        box that violates the barrier conditions least, flagged infeasible. This is
        :func:`filter_inputs`, the compiled fleet kernel's filter, run as it is.
        """
        n = q.shape[0]
        pose = np.ascontiguousarray(q[:, :3].T, dtype=np.float64)
        nominal = np.ascontiguousarray(u_nom.T, dtype=np.float64)
        out, flags = np.empty((2, n)), np.zeros((2, n), dtype=bool)
        fs, fr = np.empty((4, n)), np.zeros((N_FILTER_ROWS, n + 4))
        filter_inputs(pose, nominal, self, out, flags, fs, fr)
        return np.ascontiguousarray(out.T), flags[0], flags[1]


def project_polygon(
    z0: FloatArray, a: FloatArray, b: FloatArray, hard: np.ndarray | None = None
) -> tuple[FloatArray, bool]:
    """``argmin |z - z0|^2`` subject to ``a z <= b`` in the plane, exactly; and whether feasible.

    The brute-force form of :func:`project_rows` (every candidate at once), kept as the
    tests' independent check of it; the filter itself runs :func:`project_rows`.

    The minimizer is ``z0``, the projection of ``z0`` onto one constraint line, or
    the intersection of two lines; every candidate is tested and the nearest
    feasible one taken. With no feasible point, the candidate satisfying the
    ``hard`` rows (the input box) with the least largest violation of the others.
    """
    if a.shape[0] == 0:
        return z0.copy(), True
    hard = np.zeros(a.shape[0], bool) if hard is None else hard
    norms = np.sum(a * a, axis=-1)
    if np.any(norms == 0.0):
        raise ConfigError("fleet", "a safety constraint with a zero row (two robots at one point)")
    cands = [z0[None, :], z0 - ((a @ z0 - b) / norms)[:, None] * a]
    i, j = np.triu_indices(a.shape[0], 1)
    det = a[i, 0] * a[j, 1] - a[i, 1] * a[j, 0]
    good = np.abs(det) > 1e-12 * np.sqrt(norms[i] * norms[j])
    i, j, det = i[good], j[good], det[good]
    cands.append(
        np.stack(
            ((b[i] * a[j, 1] - b[j] * a[i, 1]) / det, (a[i, 0] * b[j] - a[j, 0] * b[i]) / det),
            axis=-1,
        )
    )
    z = np.concatenate(cands)
    viol = z @ a.T - b - FEASIBLE_TOL * (1.0 + np.abs(b))
    feasible = np.all(viol <= 0.0, axis=-1)
    if np.any(feasible):
        d = np.where(feasible, np.sum((z - z0) ** 2, axis=-1), np.inf)
        return z[int(np.argmin(d))], True
    soft = np.where(np.all(viol[:, hard] <= 0.0, axis=-1), np.max(viol[:, ~hard], axis=-1), np.inf)
    return z[int(np.argmin(soft))], False


# The filter's one source: plain functions on floats and arrays of floats, called as they
# are by the numpy fleet loop (:meth:`SafetyFilter.apply`) and compiled into the fleet
# kernel (:mod:`ringnav.fleet.kernel_numba`, with the scalar elementary functions).

INF = math.inf
# Rows of the filter's scratch: per robot ``fs`` (projection point, sin and cos of the
# heading) and per constraint ``fr`` (the row ``a``, its bound ``b``, 1.0 for the box's,
# the distance of ``z_nom`` from its line and ``|b| / |a|``).
PX, PY, SIN, COS = 0, 1, 2, 3
A_V, A_W, B, HARD, LINE, SCALE = 0, 1, 2, 3, 4, 5
N_FILTER_ROWS = 6


def barrier_row(dx: Any, dy: Any, s: Any, c: Any, rate: Any, dsafe: Any) -> tuple[Any, Any, Any]:
    """``(a_v, a_w, b)``: robot ``i``'s half of the barrier condition of the pair ``i, j``,
    ``a_v v + a_w l omega <= b``, with ``(dx, dy) = p_i - p_j`` its projection points'
    offset and ``(s, c)`` the sine and cosine of its heading (floats or arrays):
    ``a = -n_ij . R(theta_i)``, ``b = (gamma / 2) (|p_i - p_j| - D)``."""
    dist = hypot(dx, dy)
    a_v = -(dx * c + dy * s) / dist
    a_w = -(-dx * s + dy * c) / dist
    return a_v, a_w, 0.5 * rate * (dist - dsafe)


def project_rows(z0x: Any, z0y: Any, fr: Any, m: int) -> tuple[Any, Any, bool]:
    """``argmin |z - z0|^2`` subject to ``a_r . z <= b_r``, ``r < m``, exactly; and whether
    feasible (:func:`project_polygon`, the tests' brute-force check: the same candidates, in
    its order, the same choice). Row ``r`` is ``fr[A_V, r] v + fr[A_W, r] l omega <=
    fr[B, r]``, ``fr[HARD, r] = 1`` for a row of the input box. A zero row (two robots at
    one point) is ignored.

    The candidates are ``z0``, then the projections onto each line (:func:`line_foot`),
    then the vertices of pairs of lines in ``triu`` order (:func:`vertex`). A first pass
    (:func:`nearest_feasible`) tests a candidate's feasibility only when it is nearer than
    the best feasible one so far (the choice is the same, the cost far lower); only when no
    candidate is feasible does a second pass (:func:`least_violating`) take the one keeping
    the hard rows with the least largest violation of the others, flagged infeasible. (The
    helpers take the rows ``fr`` and row indices, not a function that generates candidates:
    they are inlined into the fleet kernel.)"""
    if m == 0:
        return z0x, z0y, True
    line_distances(z0x, z0y, fr, m)
    bx, by, best = nearest_feasible(z0x, z0y, fr, m)
    if best < INF:
        return bx, by, True
    sx, sy = least_violating(z0x, z0y, fr, m)
    return sx, sy, False


def norm2(fr: Any, r: int) -> Any:
    """``|a_r|^2`` of row ``r`` of ``fr``."""
    return fr[A_V, r] * fr[A_V, r] + fr[A_W, r] * fr[A_W, r]


def dist2(zx: Any, zy: Any, z0x: Any, z0y: Any) -> Any:
    """``|z - z0|^2``."""
    return (zx - z0x) * (zx - z0x) + (zy - z0y) * (zy - z0y)


def line_distances(z0x: Any, z0y: Any, fr: Any, m: int) -> None:
    """Per row ``r < m`` of ``fr``: the distance of ``z0`` from its line into ``fr[LINE, r]``
    and ``|b_r| / |a_r|`` into ``fr[SCALE, r]`` (what :func:`vertex_ruled_out` reads)."""
    for r in range(m):
        norm = math.sqrt(norm2(fr, r))
        fr[LINE, r] = abs(fr[A_V, r] * z0x + fr[A_W, r] * z0y - fr[B, r]) / norm
        fr[SCALE, r] = abs(fr[B, r]) / norm


def line_foot(z0x: Any, z0y: Any, fr: Any, r: int) -> tuple[bool, Any, Any]:
    """``(exists, x, y)``: the projection of ``z0`` onto the line of row ``r``; none for a
    zero row."""
    nr = norm2(fr, r)
    if nr == 0.0:
        return False, z0x, z0y
    f = (fr[A_V, r] * z0x + fr[A_W, r] * z0y - fr[B, r]) / nr
    return True, z0x - f * fr[A_V, r], z0y - f * fr[A_W, r]


def pair_det(fr: Any, i: int, j: int) -> tuple[Any, Any, Any]:
    """``(|a_i|^2, |a_j|^2, det [a_i; a_j])`` of rows ``i`` and ``j``."""
    return norm2(fr, i), norm2(fr, j), fr[A_V, i] * fr[A_W, j] - fr[A_W, i] * fr[A_V, j]


def vertex(fr: Any, i: int, j: int) -> tuple[bool, Any, Any]:
    """``(exists, x, y)``: the intersection of the lines of rows ``i`` and ``j``; none for
    lines within 1e-12 (relative) of parallel."""
    ni, nj, det = pair_det(fr, i, j)
    if not abs(det) > 1e-12 * math.sqrt(ni * nj):
        return False, 0.0, 0.0
    zx = (fr[B, i] * fr[A_W, j] - fr[B, j] * fr[A_W, i]) / det
    zy = (fr[A_V, i] * fr[B, j] - fr[A_V, j] * fr[B, i]) / det
    return True, zx, zy


def vertex_ruled_out(fr: Any, i: int, j: int, z_abs: Any, best: Any) -> bool:
    """Whether the vertex of rows ``i`` and ``j`` is provably no nearer ``z0`` (with
    ``z_abs = |z0x| + |z0y|``) than ``best``, without computing it: a vertex lies on both its
    lines, so it is no nearer ``z0`` than either (:func:`line_distances`).

    For lines at least 1e-3 rad from parallel, the computed vertex is within about 1e-9
    (|b_i| / |a_i| + |b_j| / |a_j|) of the true one, and the distances to the lines within
    rounding; with a slack of 1e-8 the bound is safe."""
    ni, nj, det = pair_det(fr, i, j)
    slack = 1e-8 * (z_abs + fr[SCALE, i] + fr[SCALE, j])
    lb = max(fr[LINE, i], fr[LINE, j]) - slack
    return det * det >= 1e-6 * (ni * nj) and lb > 0.0 and lb * lb * (1.0 - 1e-12) >= best


def is_feasible(zx: Any, zy: Any, fr: Any, m: int) -> bool:
    """Whether ``z`` keeps every row ``r < m`` (with the relative slack ``FEASIBLE_TOL``)."""
    for r in range(m):
        viol = zx * fr[A_V, r] + zy * fr[A_W, r] - fr[B, r]
        if viol - FEASIBLE_TOL * (1.0 + abs(fr[B, r])) > 0.0:
            return False
    return True


def worst_violation(zx: Any, zy: Any, fr: Any, m: int) -> Any:
    """The largest violation by ``z`` of the soft rows ``r < m`` (``-INF`` for none), or
    ``INF`` when it breaks a hard row (the input box)."""
    worst = -INF
    for r in range(m):
        viol = zx * fr[A_V, r] + zy * fr[A_W, r] - fr[B, r]
        viol = viol - FEASIBLE_TOL * (1.0 + abs(fr[B, r]))
        if fr[HARD, r] > 0.5:
            if viol > 0.0:
                return INF
        else:
            worst = max(worst, viol)
    return worst


def lower(score: Any, zx: Any, zy: Any, best: Any, bx: Any, by: Any) -> tuple[Any, Any, Any]:
    """``(score, zx, zy)`` if ``score < best``, else ``(best, bx, by)``: the first of equals."""
    if score < best:
        return score, zx, zy
    return best, bx, by


def nearest_feasible(z0x: Any, z0y: Any, fr: Any, m: int) -> tuple[Any, Any, Any]:
    """:func:`project_rows`' first pass: ``(x, y, |z - z0|^2)`` of the nearest feasible
    candidate, the first in candidate order of equally near ones; ``(z0x, z0y, INF)`` when
    none is feasible."""
    if dist2(z0x, z0y, z0x, z0y) < INF and is_feasible(z0x, z0y, fr, m):
        return z0x, z0y, 0.0  # z0 itself (if finite): no candidate is nearer
    best, bx, by = INF, z0x, z0y
    for r in range(m):
        exists, zx, zy = line_foot(z0x, z0y, fr, r)
        d = dist2(zx, zy, z0x, z0y)
        if exists and d < best and is_feasible(zx, zy, fr, m):
            best, bx, by = d, zx, zy
    z_abs = abs(z0x) + abs(z0y)
    for i in range(m):
        for j in range(i + 1, m):
            if best < INF and vertex_ruled_out(fr, i, j, z_abs, best):
                continue
            exists, zx, zy = vertex(fr, i, j)
            d = dist2(zx, zy, z0x, z0y)
            if exists and d < best and is_feasible(zx, zy, fr, m):
                best, bx, by = d, zx, zy
    return bx, by, best


def least_violating(z0x: Any, z0y: Any, fr: Any, m: int) -> tuple[Any, Any]:
    """:func:`project_rows`' second pass, when no candidate is feasible: the candidate that
    keeps the hard rows with the least largest violation of the others (the first in
    candidate order of equal ones; ``z0`` when none keeps the hard rows)."""
    soft, sx, sy = lower(worst_violation(z0x, z0y, fr, m), z0x, z0y, INF, z0x, z0y)
    for r in range(m):
        exists, zx, zy = line_foot(z0x, z0y, fr, r)
        if exists:
            soft, sx, sy = lower(worst_violation(zx, zy, fr, m), zx, zy, soft, sx, sy)
    for i in range(m):
        for j in range(i + 1, m):
            exists, zx, zy = vertex(fr, i, j)
            if exists:
                soft, sx, sy = lower(worst_violation(zx, zy, fr, m), zx, zy, soft, sx, sy)
    return sx, sy


def projection_points(pose: Any, look: Any, fs: Any) -> None:
    """The projection points and the headings' sine and cosine of the poses ``pose``
    (rows ``x, y, theta``) into ``fs`` (rows ``PX, PY, SIN, COS``)."""
    for i in range(fs.shape[1]):
        s, c = sincos(pose[2, i])
        fs[PX, i] = pose[0, i] + look * c
        fs[PY, i] = pose[1, i] + look * s
        fs[SIN, i] = s
        fs[COS, i] = c


def keeps_barriers(i: int, z0x: Any, z0y: Any, f: Any, fs: Any, reach2: Any) -> bool:
    """Whether robot ``i``'s input ``z = (z0x, z0y)`` keeps every barrier condition, as the
    numpy filter decides; a pair is ruled out of the test without its row when ``|z|``
    (with a relative slack of 1e-9, far above the rounding of the row's dot product) is
    below a lower bound of its ``b``, or when it is farther than ``sqrt(reach2)``."""
    rate, dsafe = f.rate, f.safe_distance
    s, c = fs[SIN, i], fs[COS, i]
    # |a . z0| <= |z0| (1 + 1e-12) for a row a of unit norm (to rounding); b grows with
    # the distance, whose hypot is at least sqrt(dx^2 + dy^2) (1 - 1e-12).
    z_hi = math.sqrt(z0x * z0x + z0y * z0y) * (1.0 + 1e-9) + 1e-300
    for j in range(fs.shape[1]):
        if j == i:
            continue
        dx = fs[PX, i] - fs[PX, j]
        dy = fs[PY, i] - fs[PY, j]
        dd2 = dx * dx + dy * dy
        if dd2 > reach2:
            continue
        if z_hi < 0.5 * rate * (math.sqrt(dd2) * (1.0 - 1e-12) - dsafe):
            continue
        a_v, a_w, bb = barrier_row(dx, dy, s, c, rate, dsafe)
        if a_v * z0x + a_w * z0y - bb > 0.0:
            return False
    return True


def barrier_rows(i: int, f: Any, fs: Any, fr: Any, reach2: Any, zmax: Any) -> int:
    """Robot ``i``'s rows of :func:`project_rows` into ``fr``: the barrier rows of the pairs
    an input in the box (``|z| <= zmax``) can bring into play, then the input box; their
    number."""
    rate, dsafe = f.rate, f.safe_distance
    s, c = fs[SIN, i], fs[COS, i]
    m = 0
    for j in range(fs.shape[1]):
        if j == i:
            continue
        dx = fs[PX, i] - fs[PX, j]
        dy = fs[PY, i] - fs[PY, j]
        if dx * dx + dy * dy > reach2:
            continue
        a_v, a_w, bb = barrier_row(dx, dy, s, c, rate, dsafe)
        # |a| is 1 to within 1e-13: a row far from the edge of "needed" is decided
        # without its hypot.
        if zmax < INF and a_v == a_v and a_w == a_w and bb <= zmax * (1.0 - 1e-9):
            needed = True
        elif zmax < INF and a_v == a_v and a_w == a_w and bb > zmax * (1.0 + 1e-9):
            needed = False
        else:
            needed = hypot(a_v, a_w) * zmax > bb
        if needed:
            fr[A_V, m] = a_v
            fr[A_W, m] = a_w
            fr[B, m] = bb
            fr[HARD, m] = 0.0
            m += 1
    return box_rows(f, fr, m)


def box_rows(f: Any, fr: Any, m: int) -> int:
    """The input box's rows into ``fr`` from row ``m`` on; the number of rows then."""
    vlim, zw = f.v_limit, f.lookahead * f.omega_limit
    if vlim > 0.0:
        fr[A_V, m], fr[A_W, m], fr[B, m], fr[HARD, m] = 1.0, 0.0, vlim, 1.0
        fr[A_V, m + 1], fr[A_W, m + 1], fr[B, m + 1], fr[HARD, m + 1] = -1.0, 0.0, vlim, 1.0
        m += 2
    if f.omega_limit > 0.0:
        fr[A_V, m], fr[A_W, m], fr[B, m], fr[HARD, m] = 0.0, 1.0, zw, 1.0
        fr[A_V, m + 1], fr[A_W, m + 1], fr[B, m + 1], fr[HARD, m + 1] = 0.0, -1.0, zw, 1.0
        m += 2
    return m


def filter_inputs(pose: Any, nominal: Any, f: Any, out: Any, flags: Any, fs: Any, fr: Any) -> None:
    """The CBF filter of robots at ``pose`` (rows ``x, y, theta`` of ``(>= 3, N)``; more rows
    are not read): the inputs ``out`` ``(2, N)`` (rows ``v, omega``) and the flags ``flags``
    ``(2, N)`` (rows ``changed``, ``infeasible``) of every robot from the nominal inputs
    ``nominal`` ``(2, N)``. ``f`` has the filter's numbers by name, as :class:`SafetyFilter`
    (``lookahead`` ``l``, ``rate`` ``gamma``, ``safe_distance`` ``D``, ``v_limit``,
    ``omega_limit``: the input box, 0 for none); the fleet kernel passes its parameter
    record. ``fs`` ``(4, N)`` (:func:`projection_points`) and ``fr`` ``(N_FILTER_ROWS, N + 4)``
    (the rows of :func:`project_rows`) are scratch.

    A robot whose nominal input keeps every barrier condition and the box keeps it
    (:func:`keeps_barriers`). Only the robots the filter changes build their rows
    (:func:`barrier_rows`)."""
    look, vlim, wlim = f.lookahead, f.v_limit, f.omega_limit
    zw = look * wlim
    zmax = hypot(vlim, zw) if (vlim > 0.0 and wlim > 0.0) else INF
    # Pairs farther apart than this cannot constrain an input in the box (numpy: "needed").
    reach = f.safe_distance + 2.0 * zmax * (1.0 + 1e-9) / f.rate + 1e-12
    reach2 = reach * reach
    projection_points(pose, look, fs)
    for i in range(fs.shape[1]):
        z0x = nominal[0, i]
        z0y = look * nominal[1, i]
        in_box = True
        if vlim > 0.0:
            in_box = in_box and z0x <= vlim and -z0x <= vlim
        if wlim > 0.0:
            in_box = in_box and z0y <= zw and -z0y <= zw
        flags[1, i] = False
        if in_box and keeps_barriers(i, z0x, z0y, f, fs, reach2):
            out[0, i] = nominal[0, i]
            out[1, i] = nominal[1, i]
            flags[0, i] = False
            continue
        flags[0, i] = True
        zx, zy, feasible = project_rows(z0x, z0y, fr, barrier_rows(i, f, fs, fr, reach2, zmax))
        out[0, i] = zx
        out[1, i] = zy / look
        flags[1, i] = not feasible
