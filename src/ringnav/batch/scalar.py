"""One batch member, scalar code: the source of the compiled member kernel.

:func:`run_member` simulates one member with its whole time loop: the
operations, in their order, of the single-run engine :func:`ringnav.sim.simulate`
(reference, errors (22), the law (26)-(27) with the sampled sign, a zero-order
hold, RK4 steps of the unicycle (1)-(3) with the reference between samples),
each one a call of the model formulas (:mod:`ringnav.batch.closed_loop`); the
metrics of :func:`ringnav.metrics.compute_metrics` are accumulated sample by
sample (:mod:`ringnav.metrics.stream`) instead of storing the time series.

It is plain Python. :mod:`ringnav.batch.kernel_numba` compiles a copy in which
the elementary functions are the scalar ones (:func:`ringnav.core.elementary.rebind`);
:func:`run_members_python` runs the same copy through the interpreter (the
"plain Python loop" of the benchmark).
"""

from __future__ import annotations

import math

import numpy as np

from ringnav.batch.closed_loop import (
    advance,
    control,
    disturbance,
    exit_reference,
    exit_start,
    healthy,
    lane_state,
)
from ringnav.batch.layout import (
    A1,
    A2,
    CX,
    CY,
    DIST_KIND,
    DSIGN,
    EPS,
    EXIT_AFTER,
    EXIT_ANGLE,
    EXIT_ON,
    EXIT_RAMP,
    HOLD,
    K1,
    K2,
    K3,
    KS,
    LANE_DUR,
    LANE_R,
    LANE_T,
    LIM_HALF,
    LIM_RADIUS,
    LIM_V,
    LIM_W,
    LIM_WHEEL,
    MU,
    N_METRICS,
    OBS,
    P1,
    P2,
    PHI,
    REF_CIRCLE,
    REF_GOVERNED,
    REF_KIND,
    REF_LANES,
    RHO,
    SIGN_MODE,
    VMAX,
    W1,
    W2,
    WMAX,
)  # fmt: skip
from ringnav.controllers.base import limit_inputs
from ringnav.core.elementary import SCALAR, atan2, rebind, sin
from ringnav.core.fastmath import fast_atan2 as fast_atan2
from ringnav.core.fastmath import fast_sincos as fast_sincos
from ringnav.core.fastmath import fast_wrap as fast_wrap
from ringnav.metrics import RING_TOLERANCE, TRANSIENT_WINDOW
from ringnav.metrics.stream import finish_metrics, neumaier, peaks, ring_error, unwrap_correction

PI = math.pi
TWO_PI = 2.0 * math.pi
NAN = math.nan


def reference_params(p):  # type: ignore[no-untyped-def]
    """``(vdp, governed, mu, eps, rho, cx, cy, sgn, vmax, wmax)`` of a packed row."""
    kind = p[REF_KIND]
    return (
        kind != REF_CIRCLE, kind == REF_GOVERNED, p[MU], p[EPS], p[RHO], p[CX], p[CY],
        p[DSIGN], p[VMAX], p[WMAX],
    )  # fmt: skip


def lane_params(p):  # type: ignore[no-untyped-def]
    """``(lane, (duration, starts, radii), ring radius)`` of a packed row: whether the
    member changes lanes, its schedule (:func:`ringnav.batch.closed_loop.lane_state`)
    and the radius of the ring the metrics measure against (the last lane)."""
    lane = p[REF_KIND] == REF_LANES
    starts = (p[LANE_T], p[LANE_T + 1], p[LANE_T + 2], p[LANE_T + 3])
    radii = (p[LANE_R], p[LANE_R + 1], p[LANE_R + 2], p[LANE_R + 3])
    ring = p[LANE_R + 3] if lane else p[RHO]
    return lane, (p[LANE_DUR], starts, radii), ring


def law_params(p):  # type: ignore[no-untyped-def]
    """``(k1, k2, k3, ks, mode, phi, observer gain)`` of a packed row."""
    return p[K1], p[K2], p[K3], p[KS], p[SIGN_MODE], p[PHI], p[OBS]


def limit_params(p):  # type: ignore[no-untyped-def]
    """``(limited, (max_v, max_omega, max_wheel, half separation, wheel radius))``."""
    lim = (p[LIM_V], p[LIM_W], p[LIM_WHEEL], p[LIM_HALF], p[LIM_RADIUS])
    return (lim[0] > 0.0) | (lim[1] > 0.0) | (lim[2] > 0.0), lim


def limited(v, om, on, lim):  # type: ignore[no-untyped-def]
    """The inputs after the robot's limits (:func:`ringnav.controllers.base.limit_inputs`)
    when ``on``, else unchanged."""
    if on:
        return limit_inputs(v, om, lim[0], lim[1], lim[2], lim[3], lim[4])
    return v, om


def disturbance_params(p):  # type: ignore[no-untyped-def]
    """``(kind, a1, a2, w1, w2, p1, p2, hold)`` of a packed row."""
    return p[DIST_KIND], p[A1], p[A2], p[W1], p[W2], p[P1], p[P2], p[HOLD]


def exit_params(p):  # type: ignore[no-untyped-def]
    """``(on, angle, after, ramp)``: the ring exit of a packed row
    (:func:`ringnav.batch.closed_loop.exit_start`)."""
    return p[EXIT_ON] > 0.5, p[EXIT_ANGLE], p[EXIT_AFTER], p[EXIT_RAMP]


def member_params(p):  # type: ignore[no-untyped-def]
    """Every parameter of a packed row, as the tuples :func:`sample` and :func:`period`
    read: reference, law, disturbance, lanes, input limits, ring exit."""
    return (
        reference_params(p), law_params(p), disturbance_params(p), lane_params(p),
        limit_params(p), exit_params(p),
    )  # fmt: skip


def sample(m, x, y, th, sa, sb, t, dt, radius, drift, pred, ex):  # type: ignore[no-untyped-def]
    """One control sample of the member ``m`` (:func:`member_params`) at time ``t``:
    ``(healthy, x_r, y_r, theta_r, v_r, omega_r, e1, e2, e3, v, omega, drift, pred)``,
    the inputs after the robot's limits."""
    vdp, gov, mu, eps, rho, cx, cy, sgn, vmax, wmax = m[0]
    k1, k2, k3, ks, mode, phi, gain = m[1]
    lane, lanes, _ = m[3]
    rho_t, rate = lane_state(lane, t, rho, lanes)
    xr, yr, thr, vr, wr, e1, e2, e3, v, om, drift, pred = control(
        vdp, gov, lane, x, y, th, sa, sb, cx, cy, mu, eps, rho_t, rate, sgn, vmax, wmax, k1,
        k2, k3, ks, mode, phi, dt, True, gain, drift, pred, exit_reference(m[5], ex),
    )  # fmt: skip
    v, om = limited(v, om, m[4][0], m[4][1])
    ok = healthy(x, y, th, v, om, xr, yr, radius, dt)
    return ok, xr, yr, thr, vr, wr, e1, e2, e3, v, om, drift, pred


def period(m, x, y, th, sa, sb, v, om, t, h, sub, table, tstart, tlen, ex):  # type: ignore[no-untyped-def]
    """The member ``m`` over one control period from ``t`` with ``(v, omega)`` held
    (:func:`ringnav.batch.closed_loop.advance`): ``(x, y, theta, sa, sb, exit state)``."""
    vdp, gov, mu, eps, rho, cx, cy, sgn, vmax, wmax = m[0]
    dkind, a1, a2, w1, w2, p1, p2, hold = m[2]
    lane, lanes, _ = m[3]
    return advance(
        x, y, th, sa, sb, v, om, t, h, sub, vdp, gov, lane,
        (cx, cy, mu, eps, rho, sgn, vmax, wmax, lanes),
        dkind, a1, a2, w1, w2, p1, p2, hold, table, tstart, tlen, m[5], ex,
    )  # fmt: skip


def run_member(p, q0, s0, table, tstart, tlen, n, dt, sub, radius, m_out, f_out):  # type: ignore[no-untyped-def]
    """Simulate one member and write its metrics row ``m_out`` and final state ``f_out``.

    Parameters
    ----------
    p : array (N_PARAMS,)
        The member's packed parameters (:mod:`ringnav.batch.layout`).
    q0 : array (3,)
        Robot start pose.
    s0 : array (2,)
        Reference start state (the circle uses the first value, its phase).
    table : array (M, 2)
        All members' random-disturbance tables, concatenated.
    tstart, tlen : int
        Where this member's table starts in ``table`` and its length.
    n, dt, sub, radius
        Control periods, period (s), RK4 steps per period, divergence radius (m).
    """
    m = member_params(p)
    vdp, cx, cy = m[0][0], m[0][5], m[0][6]
    ring = m[3][2]
    drift = 0.0
    pred = NAN
    h = dt / sub
    tol = RING_TOLERANCE * ring

    x = q0[0]
    y = q0[1]
    th = q0[2]
    sa = s0[0]
    sb = s0[1]
    ex = exit_start(m[5], sa, sb, cx, cy)

    pk = (-math.inf, -math.inf, -math.inf, -math.inf, -math.inf, -math.inf)
    ult_e1 = -math.inf
    ult_s3 = -math.inf
    half = n // 2
    iae_pos = 0.0
    c_pos = 0.0
    iae_e3 = 0.0
    c_e3 = 0.0
    last_out = -1
    n_samples = n + 1
    tail = n_samples - max(2, n_samples // 10)
    ang_first = 0.0
    ang_prev = 0.0
    corr = 0.0
    died_at = NAN
    final = (NAN, NAN, NAN, NAN)

    for k in range(n + 1):
        t = k * dt
        ok, _, _, _, _, _, e1, e2, e3, v, om, drift, pred = sample(
            m, x, y, th, sa, sb, t, dt, radius, drift, pred, ex
        )
        if not ok:
            died_at = t
            last_out = n
            break
        # Streamed metrics of this sample.
        ae1 = abs(e1)
        ae2 = abs(e2)
        ae3 = abs(e3)
        pk = peaks(pk[0], pk[1], pk[2], pk[3], pk[4], pk[5], v, om, ae1, ae2, ae3)
        if k >= half:
            ult_e1 = max(ult_e1, ae1)
            ult_s3 = max(ult_s3, abs(sin(e3)))
        if t < TRANSIENT_WINDOW:
            iae_pos, c_pos = neumaier(iae_pos, c_pos, ae1 + ae2)
            iae_e3, c_e3 = neumaier(iae_e3, c_e3, ae3)
        rerr = ring_error(x, y, cx, cy, ring)
        if not rerr < tol:
            last_out = k
        if k >= tail:
            ang = atan2(y - cy, x - cx)
            if k == tail:
                ang_first = ang
            else:
                corr = unwrap_correction(ang, ang_prev, corr)
            ang_prev = ang
        if k == n:
            final = (ae1, ae2, ae3, rerr)
            break
        # Zero-order hold of (v, om); RK4 of robot and reference between samples.
        x, y, th, sa, sb, ex = period(
            m, x, y, th, sa, sb, v, om, t, h, sub, table, tstart, tlen, ex
        )

    swept = (ang_prev + corr) - ang_first
    iae = (iae_pos, c_pos, iae_e3, c_e3)
    row = finish_metrics(pk, (ult_e1, ult_s3), iae, final, last_out, swept, died_at, n, dt)
    for i in range(N_METRICS):
        m_out[i] = row[i]
    f_out[0] = x
    f_out[1] = y
    f_out[2] = th
    f_out[3] = sa
    f_out[4] = sb if vdp else 0.0


#: Columns of the record written by :func:`run_record`: the signals of
#: :data:`ringnav.sim.trajectory.SIGNALS` but ``t`` and ``V`` (both derived afterwards).
RECORD: tuple[str, ...] = ("x", "y", "theta", "x_r", "y_r", "theta_r", "v_r", "omega_r")
RECORD += ("e1", "e2", "e3", "v", "omega", "d1", "d2")


def continued(w, previous):  # type: ignore[no-untyped-def]
    """``w + 2 pi k`` with the integer ``k`` that lands nearest ``previous``
    (:func:`ringnav.core.angles.nearest_turn` for one float)."""
    return w + TWO_PI * float(round((previous - w) / TWO_PI))


def run_record(p, q0, s0, table, tstart, tlen, n, dt, sub, radius, every, rec):  # type: ignore[no-untyped-def]
    """One run with its time series: row ``j`` of ``rec`` (shape
    ``(n // every + 1, len(RECORD))``, NaN-filled by the caller) gets the signals of
    :data:`RECORD` at ``t = j every dt`` (every ``every``-th sample, ``sim.record_every``).

    The operations of :func:`run_member`, in its order, with the headings made
    continuous as :func:`ringnav.sim.simulate` records them. Returns the time of
    divergence (NaN when the run completed); the rows from that sample on stay NaN.
    """
    m = member_params(p)
    dkind, a1, a2, w1, w2, p1, p2, hold = m[2]
    drift = 0.0
    pred = NAN
    h = dt / sub
    x = q0[0]
    y = q0[1]
    th = q0[2]
    sa = s0[0]
    sb = s0[1]
    ex = exit_start(m[5], sa, sb, m[0][5], m[0][6])
    th_c = th
    thr_c = NAN
    for k in range(n + 1):
        t = k * dt
        ok, xr, yr, thr, vr, wr, e1, e2, e3, v, om, drift, pred = sample(
            m, x, y, th, sa, sb, t, dt, radius, drift, pred, ex
        )
        if not ok:
            return t
        d1, d2 = disturbance(t, dkind, a1, a2, w1, w2, p1, p2, hold, table, tstart, tlen)
        th_c = continued(th, th_c)
        thr_c = thr if k == 0 else continued(thr, thr_c)
        if k % every == 0:
            row = rec[k // every]
            row[0] = x
            row[1] = y
            row[2] = th_c
            row[3] = xr
            row[4] = yr
            row[5] = thr_c
            row[6] = vr
            row[7] = wr
            row[8] = e1
            row[9] = e2
            row[10] = e3
            row[11] = v
            row[12] = om
            row[13] = d1
            row[14] = d2
        if k == n:
            break
        x, y, th, sa, sb, ex = period(
            m, x, y, th, sa, sb, v, om, t, h, sub, table, tstart, tlen, ex
        )
    return NAN


#: Bound to ``numba.prange`` in the compiled copy of :func:`run_members_parallel`.
prange = range
member = run_member


def run_members(P, Q0, S0, table, tstart, tlen, valid, n, dt, sub, radius, M, F):  # type: ignore[no-untyped-def]
    """Every valid member in turn."""
    for i in range(P.shape[0]):
        if valid[i]:
            member(P[i], Q0[i], S0[i], table, tstart[i], tlen[i], n, dt, sub, radius, M[i], F[i])


def run_members_parallel(P, Q0, S0, table, tstart, tlen, valid, n, dt, sub, radius, M, F):  # type: ignore[no-untyped-def]
    """Every valid member, in parallel once compiled."""
    for i in prange(P.shape[0]):
        if valid[i]:
            member(P[i], Q0[i], S0[i], table, tstart[i], tlen[i], n, dt, sub, radius, M[i], F[i])


#: :func:`run_member` with the scalar elementary functions, for the interpreter.
interpreted_member = rebind(run_member, SCALAR)
#: :func:`run_record` likewise: the single run without numba.
interpreted_record = rebind(run_record, SCALAR)


def run_members_python(P, Q0, S0, table, tstart, tlen, valid, n, dt, sub, radius, M, F):  # type: ignore[no-untyped-def]
    """Every valid member through the interpreter (the benchmark's plain Python loop)."""
    with np.errstate(all="ignore"):  # numpy floats: inf and NaN as in the compiled kernel
        for i in range(P.shape[0]):
            if valid[i]:
                interpreted_member(
                    P[i], Q0[i], S0[i], table, tstart[i], tlen[i], n, dt, sub, radius, M[i], F[i]
                )
