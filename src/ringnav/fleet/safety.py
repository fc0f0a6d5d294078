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

from dataclasses import dataclass

import numpy as np

from ringnav.errors import ConfigError, require_nonnegative, require_positive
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
        dist = np.hypot(diff[..., 0], diff[..., 1])
        dist[np.arange(n), np.arange(n)] = 1.0  # the void diagonal
        c, s = np.cos(q[:, 2]), np.sin(q[:, 2])
        # -(p_i - p_j)/|p_i - p_j| . R(theta_i) z: the row in z = (v, l omega) coordinates.
        a_v = -(diff[..., 0] * c[:, None] + diff[..., 1] * s[:, None]) / dist
        a_w = -(-diff[..., 0] * s[:, None] + diff[..., 1] * c[:, None]) / dist
        a = np.stack((a_v, a_w), axis=-1)
        b = 0.5 * self.rate * (dist - self.safe_distance)
        n = q.shape[0]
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
        box that violates the barrier conditions least, flagged infeasible.
        """
        n = q.shape[0]
        l = self.lookahead
        z_nom = np.stack((u_nom[:, 0], l * u_nom[:, 1]), axis=-1)
        a, b = self.constraints(q)
        box_a, box_b = self.box()
        slack = np.einsum("ijk,ik->ij", a, z_nom) - b
        in_box = np.all(z_nom @ box_a.T <= box_b, axis=-1) if box_b.size else np.ones(n, bool)
        ok = np.all(slack <= 0.0, axis=-1) & in_box
        u = u_nom.copy()
        changed = ~ok
        infeasible = np.zeros(n, dtype=bool)
        zmax = float(np.hypot(box_b[0], box_b[2])) if box_b.size == 4 else np.inf
        for i in np.flatnonzero(~ok):
            keep = np.arange(n) != i
            rows, rhs = a[i, keep], b[i, keep]
            # A half-plane that every input in the box satisfies adds nothing.
            needed = np.hypot(rows[:, 0], rows[:, 1]) * zmax > rhs
            z, feasible = project_polygon(
                z_nom[i],
                np.concatenate((rows[needed], box_a)),
                np.concatenate((rhs[needed], box_b)),
                hard=np.concatenate((np.zeros(int(needed.sum()), bool), np.ones(len(box_b), bool))),
            )
            u[i, 0], u[i, 1] = z[0], z[1] / l
            infeasible[i] = not feasible
        return u, changed, infeasible


def project_polygon(
    z0: FloatArray, a: FloatArray, b: FloatArray, hard: np.ndarray | None = None
) -> tuple[FloatArray, bool]:
    """``argmin |z - z0|^2`` subject to ``a z <= b`` in the plane, exactly; and whether feasible.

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
