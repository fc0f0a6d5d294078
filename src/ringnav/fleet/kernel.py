# mypy: allow-untyped-defs
"""One fleet episode, scalar code: the source of the compiled fleet kernel.

:func:`run_episode` simulates one episode (a fleet of N robots) with its whole
time loop, in the order of :func:`ringnav.fleet.simulate_fleet`: at each
sample the join weights, the slot phases, admission (:func:`admit`: who is held
off the ring, ``fleet.hold_gap``), the references' signals re-timed by
``lambda_i`` (:func:`ringnav.fleet.phase.time_scale`), the errors (22), the law
(26)-(27), the input limits, the CBF filter, then RK4 steps of the N unicycles
and the N coupled oscillators with the inputs held. The model formulas are the
single robot's (:mod:`ringnav.batch.closed_loop`'s and the model modules' scalar
functions) and the fleet's: the CBF filter is :func:`ringnav.fleet.safety.filter_inputs`,
the one the numpy loop runs. What is still written here on floats, next to its numpy
form: the consensus of the slots (:func:`consensus_slots`, the scalar form of
:func:`ringnav.fleet.phase.consensus`), a join weight and admission. The numpy loop
stays the reference; ``tests/fleet/test_fleet_kernel.py`` checks the kernel against it.

The fleet metrics of :func:`ringnav.fleet.metrics.fleet_metrics` are streamed
sample by sample (:data:`KERNEL_METRICS`); no time series is stored unless a
record array is given (the agreement test's). Pairs of robots whose projection
points are farther apart than ``D + 2 |z|max / gamma`` are culled before the
filter's rows are built: no input in the box can bring such a pair's barrier
condition into play (the numpy filter drops the same rows).

Plain Python on numpy arrays; :mod:`ringnav.fleet.kernel_numba` compiles it with
the numpy loop's own elementary functions (:func:`ringnav.core.elementary.rebind`).
"""

from __future__ import annotations

import math
from dataclasses import astuple, fields, make_dataclass
from typing import Any

import numpy as np

from ringnav.batch.closed_loop import disturbance
from ringnav.controllers.base import limit_inputs
from ringnav.controllers.errors import tracking_errors
from ringnav.controllers.law import sliding_mode_inputs
from ringnav.core.elementary import hypot, isfinite, wrap
from ringnav.fleet.metrics import SPACING_TOLERANCE_DEG, STREAMED_FLEET_METRICS
from ringnav.fleet.model import ADMITTED, APPROACH, HOLD, AdmissionParams, admit, join_step
from ringnav.fleet.phase import (
    SLOTS,
    THETA,
    U,
    W,
    consensus_slots,
    heard_links,
    polar_phase,
    time_scale,
    turn_nearest,
)
from ringnav.fleet.safety import N_FILTER_ROWS, filter_inputs
from ringnav.fleet.simulate import FLEET_SIGNALS
from ringnav.metrics import RING_TOLERANCE
from ringnav.plants.unicycle import unicycle_field
from ringnav.references.vdp import vdp_field, vdp_signals, vdp_turn_rate
from ringnav.sim.rk4 import rk4_combine, rk4_full, rk4_half, rk4_stage_times

TWO_PI = 2.0 * math.pi
NAN = math.nan
INF = math.inf
DEG = 180.0 / math.pi


#: The kernel's numbers beyond those of the joins and admission
#: (:class:`~ringnav.fleet.model.AdmissionParams`): the law's gains, the code of its sign
#: mode and ``phi``; ``all_to_all`` (1.0: the coupling ``all``), the consensus gain and
#: ``max_scale``; the footprint ``radius``; the filter's (``filter_on`` 1.0 when on,
#: ``safe_distance``, ``lookahead``, ``rate``); the input limits; the disturbance's
#: (``dist_kind`` a code of :mod:`ringnav.batch.layout`, ``hold``).
KERNEL_FIELDS: tuple[str, ...] = (
    "k1", "k2", "k3", "ks", "sign_mode", "phi", "all_to_all", "gain", "max_scale", "radius",
    "filter_on", "safe_distance", "lookahead", "rate", "v_limit", "omega_limit", "dist_kind",
    "hold",
)  # fmt: skip

#: The numbers of one episode that are not per robot: the kernel's parameter record. Its
#: fields are the layout (:data:`PARAMS_DTYPE` is made from them) and the kernel reads
#: each by its name (``p.mu``): those of :class:`~ringnav.fleet.model.AdmissionParams`
#: (the joins and admission read them by the same names in the numpy loop), then
#: :data:`KERNEL_FIELDS`. Fields named as a field of :class:`~ringnav.fleet.model.Fleet`
#: take that field's value (:func:`ringnav.fleet.batch.pack_episode`).
EpisodeParams: Any = make_dataclass(
    "EpisodeParams",
    [(name, float) for name in (*AdmissionParams._fields, *KERNEL_FIELDS)],
    frozen=True, slots=True, kw_only=True,
)  # fmt: skip
EpisodeParams.__module__ = __name__


#: The parameter record's layout, one float64 a field of :class:`EpisodeParams`.
PARAMS_DTYPE = np.dtype([(f.name, np.float64) for f in fields(EpisodeParams)])


def param_record(params: Any) -> np.record:
    """``params`` as one record of :data:`PARAMS_DTYPE` (its fields read as attributes)."""
    return np.rec.array([astuple(params)], dtype=PARAMS_DTYPE)[0]


# Rows of the per-robot scratch ``rs``: the reference's ring phase, speed (19) and turn
# rate (21) at the sample (the first RK4 stage's too), and the robot's ring phase.
REF_PHASE, REF_SPEED, REF_TURN, ROBOT_PHASE = 0, 1, 2, 3

# Columns of an episode's robot disturbance parameters (amplitude, frequency, phase).
DA1, DA2, DW1, DW2, DP1, DP2 = range(6)

#: The streamed metrics, in column order (the names of ``fleet_metrics``).
KERNEL_METRICS: tuple[str, ...] = STREAMED_FLEET_METRICS
N_METRICS = len(KERNEL_METRICS)

#: The signals of a record (``ringnav run``, the agreement tests), per sample and robot: those
#: of the numpy fleet loop (:data:`ringnav.fleet.FLEET_SIGNALS`, headings unwrapped) but
#: ``V``, which the caller computes from the errors with the law's own Lyapunov function.
RECORD_SIGNALS: tuple[str, ...] = tuple(name for name in FLEET_SIGNALS if name != "V")
N_RECORD = len(RECORD_SIGNALS)
(
    R_X, R_Y, R_THETA, R_XR, R_YR, R_THETAR, R_VR, R_WR, R_E1, R_E2, R_E3, R_V, R_W, R_D1, R_D2,
    R_LAMBDA, R_VNOM, R_WNOM, R_FILTERED, R_INFEASIBLE, R_HEARD,
) = range(N_RECORD)  # fmt: skip

STATUS_OK_CODE, STATUS_DIVERGED_CODE = 0, 1


def run_episode(
    p,
    q0,
    s0,
    order,
    psi0,
    delta,
    target,
    dpar,
    table,
    tstart,
    tlen,
    n,
    dt,
    sub,
    radius,
    m_out,
    f_out,
    rec,
):
    """Simulate one episode; write its metrics row ``m_out`` (:data:`KERNEL_METRICS`) and
    final states ``f_out`` ``(N, 5)``; return its status code. ``rec`` ``(n + 1, N,
    N_RECORD)`` receives :data:`RECORD_SIGNALS` when it has rows (else nothing).

    ``order``, ``psi0``, ``delta`` and ``target`` are the slots of
    :meth:`ringnav.fleet.model.Fleet.slots` and the target gaps; ``dpar`` ``(N, 6)`` and
    ``tstart``, ``tlen`` ``(N,)`` the robots' disturbances (``table``: random ones).
    """
    nr = q0.shape[0]
    cx, cy, sgn = p.cx, p.cy, p.sign
    mu, eps, rho = p.mu, p.eps, p.rho
    k1, k2, k3, ks, mode, phi = p.k1, p.k2, p.k3, p.ks, p.sign_mode, p.phi
    vlim, wlim = p.v_limit, p.omega_limit
    limited = vlim > 0.0 or wlim > 0.0
    safe = p.filter_on > 0.5
    look, rate, dsafe = p.lookahead, p.rate, p.safe_distance
    all_to_all, gain = p.all_to_all > 0.5, p.gain
    cmax, vmax, wmax = p.max_scale, p.v_max, p.omega_max
    dkind, hold = p.dist_kind, p.hold
    band = p.join_band * rho
    h = dt / sub
    recording = rec.shape[0] > 0
    x = q0[:, 0].copy()
    y = q0[:, 1].copy()
    th = q0[:, 2].copy()
    sa = s0[:, 0].copy()
    sb = s0[:, 1].copy()
    psi = psi0.copy()
    joined = np.empty(nr)
    heard = np.empty(nr)
    cs = np.empty((3, nr))
    ci = np.empty((3, nr), dtype=np.int64)
    for kk in range(nr):
        ci[SLOTS, kk] = order[kk]
    lam = np.empty(nr)
    vr = np.empty(nr)
    wr = np.empty(nr)
    v = np.empty(nr)
    om = np.empty(nr)
    vn = np.empty(nr)
    wn = np.empty(nr)
    d1 = np.zeros((3, nr))
    d2 = np.zeros((3, nr))
    changed = np.zeros(nr, dtype=np.bool_)
    infeasible = np.zeros(nr, dtype=np.bool_)
    fs = np.empty((4, nr))
    rs = np.empty((4, nr))
    stage = np.full(nr, ADMITTED, dtype=np.int64)
    lead = np.zeros(nr)
    fr = np.zeros((N_FILTER_ROWS, nr + 4))
    zs = np.empty((5, nr))
    ks_ = np.empty((4, 5, nr))
    inside = np.zeros((nr, nr), dtype=np.bool_)
    prev_vr = np.zeros(nr)
    prev_circ = np.zeros(nr, dtype=np.bool_)
    tol_ring = RING_TOLERANCE * rho
    gap = p.hold_gap
    admitting = False
    for r in range(nr):
        off = abs(hypot(sa[r] - cx, sb[r] - cy) - rho)
        joined[r] = -INF if off <= band else NAN
        # Admission (Fleet.admission_start): a reference off the ring approaches.
        if gap > 0.0 and not off <= band:
            stage[r] = APPROACH
            admitting = True
    # Streamed metrics.
    last_bad = -1
    final_gap = NAN
    final_ref = NAN
    min_dist = INF
    min_d2 = INF
    contact2 = (2.0 * p.radius) * (2.0 * p.radius)
    n_coll = 0
    n_filtered = 0
    n_infeasible = 0
    n_robot_samples = 0
    lam_min = INF
    lam_max = -INF
    pk_slow = -INF
    pk_decel = -INF
    pk_cut = -INF
    status = STATUS_OK_CODE
    gap_err = 0.0
    for k in range(n + 1):
        t = k * dt
        # The slot phases and the joins (fleet.model.join_step, the numpy loop's too).
        join_step(t, sa, sb, order, psi, delta, joined, heard, cs[W], rs[REF_PHASE], p, nr)
        # Admission (Fleet.admit): who holds off the ring, who is released into its slot.
        if admitting:
            admitting = admit(sa, sb, psi, delta, order, heard, stage, lead, p, nr)
        # References re-timed by the consensus, the law, the limits, the filter.
        for kk in range(nr):
            cs[THETA, kk] = psi[kk] + delta[kk]
        heard_links(cs, ci, nr)
        consensus_slots(cs, ci, nr, all_to_all, gain)
        for r in range(nr):
            xr, yr, thr, vr0, wr0 = vdp_signals(sa[r], sb[r], cx, cy, mu, eps, rho, sgn)
            rs[REF_SPEED, r] = vr0
            rs[REF_TURN, r] = wr0
            lam[r] = time_scale(cs[U, r], mu, cmax, vr0, wr0, vmax, wmax)
            if stage[r] == HOLD:
                lam[r] = 0.0  # waits for admission
            vr[r] = lam[r] * vr0
            wr[r] = lam[r] * wr0
            e1, e2, e3 = tracking_errors(x[r], y[r], th[r], xr, yr, thr)
            if recording:
                rec[k, r, R_XR], rec[k, r, R_YR] = xr, yr
                # the record's headings are continuous, as the numpy loop's
                thr_c = thr if k == 0 else turn_nearest(thr, rec[k - 1, r, R_THETAR])
                rec[k, r, R_THETAR] = thr_c
                rec[k, r, R_E1], rec[k, r, R_E2], rec[k, r, R_E3] = e1, e2, e3
            vv, ww = sliding_mode_inputs(e1, e2, e3, vr[r], wr[r], k1, k2, k3, ks, mode, phi, dt)
            if limited:
                vv, ww = limit_inputs(vv, ww, vlim, wlim, 0.0, 1.0, 1.0)
            vn[r] = vv
            wn[r] = ww
        if safe:
            filter_inputs(x, y, th, vn, wn, look, rate, dsafe, vlim, wlim, v, om, changed,
                          infeasible, fs, fr)  # fmt: skip
        else:
            for r in range(nr):
                v[r] = vn[r]
                om[r] = wn[r]
                changed[r] = False
                infeasible[r] = False
        # Metrics of this sample.
        gap_err = 0.0
        if nr > 1:
            for r in range(nr):
                rs[ROBOT_PHASE, r] = polar_phase(x[r], y[r], cx, cy, sgn)
            for kk in range(nr):
                a = order[kk - 1] if kk > 0 else order[nr - 1]
                b = order[kk]
                e = abs(wrap(rs[ROBOT_PHASE, a] - rs[ROBOT_PHASE, b] - target[kk]))
                gap_err = e if not e <= gap_err else gap_err
            gap_err = gap_err * DEG
        if not gap_err <= SPACING_TOLERANCE_DEG:
            last_bad = k
        for i in range(nr):
            for j in range(i + 1, nr):
                dx = x[i] - x[j]
                dy = y[i] - y[j]
                dd2 = dx * dx + dy * dy
                if not dd2 >= min_d2:  # the square root only for a new closest pair
                    min_d2 = dd2
                    min_dist = hypot(dx, dy)
                now = dd2 < contact2
                if now and (k == 0 or not inside[i, j]):
                    n_coll += 1
                inside[i, j] = now
        for r in range(nr):
            n_robot_samples += 1
            n_filtered += 1 if changed[r] else 0
            n_infeasible += 1 if infeasible[r] else 0
            if isfinite(lam[r]):
                lam_min = min(lam_min, lam[r])
                lam_max = max(lam_max, lam[r])
            on = abs(hypot(x[r] - cx, y[r] - cy) - rho) <= tol_ring
            on_r = abs(hypot(sa[r] - cx, sb[r] - cy) - rho) <= tol_ring
            circ = on and on_r and heard[r] >= 1.0
            if circ:
                slow = mu * rho - vr[r]
                cut = vn[r] - v[r]
                if isfinite(slow):
                    pk_slow = max(pk_slow, slow)
                if isfinite(cut):
                    pk_cut = max(pk_cut, cut)
                if k > 0 and prev_circ[r]:
                    decel = -(vr[r] - prev_vr[r]) / (k * dt - (k - 1) * dt)
                    if isfinite(decel):
                        pk_decel = max(pk_decel, decel)
            prev_circ[r] = circ
            prev_vr[r] = vr[r]
        if recording:
            for r in range(nr):
                rec[k, r, R_X] = x[r]
                rec[k, r, R_Y] = y[r]
                rec[k, r, R_THETA] = (
                    th[r] if k == 0 else turn_nearest(th[r], rec[k - 1, r, R_THETA])
                )
                rec[k, r, R_VR] = vr[r]
                rec[k, r, R_WR] = wr[r]
                rec[k, r, R_V] = v[r]
                rec[k, r, R_W] = om[r]
                dd1, dd2 = disturbance(t, dkind, dpar[r, DA1], dpar[r, DA2], dpar[r, DW1],
                                       dpar[r, DW2], dpar[r, DP1], dpar[r, DP2], hold, table,
                                       tstart[r], tlen[r])  # fmt: skip
                rec[k, r, R_D1] = dd1
                rec[k, r, R_D2] = dd2
                rec[k, r, R_LAMBDA] = lam[r]
                rec[k, r, R_VNOM] = vn[r]
                rec[k, r, R_WNOM] = wn[r]
                rec[k, r, R_FILTERED] = 1.0 if changed[r] else 0.0
                rec[k, r, R_INFEASIBLE] = 1.0 if infeasible[r] else 0.0
                rec[k, r, R_HEARD] = heard[r]
        ok = True
        for r in range(nr):
            fin = isfinite(x[r]) and isfinite(y[r]) and isfinite(th[r])
            fin = fin and isfinite(sa[r]) and isfinite(sb[r]) and isfinite(v[r]) and isfinite(om[r])
            ok = ok and fin and hypot(x[r], y[r]) < radius
        if not ok:
            status = STATUS_DIVERGED_CODE
            break
        if k == n:
            final_gap = gap_err
            if nr > 1:
                worst = 0.0
                for kk in range(nr):
                    a = order[kk - 1] if kk > 0 else order[nr - 1]
                    b = order[kk]
                    pa = polar_phase(sa[a], sb[a], cx, cy, sgn)
                    pb = polar_phase(sa[b], sb[b], cx, cy, sgn)
                    e = abs(wrap(pa - pb - target[kk]))
                    worst = e if not e <= worst else worst
                final_ref = worst * DEG
            else:
                final_ref = 0.0
            break
        # RK4 steps of the robots and the coupled references, inputs held.
        for jsub in range(sub):
            tau = t + jsub * h
            t_mid, t_end = rk4_stage_times(tau, h)
            if dkind != 0.0:
                for r in range(nr):
                    a1, a2, w1, w2 = dpar[r, DA1], dpar[r, DA2], dpar[r, DW1], dpar[r, DW2]
                    f1, f2 = dpar[r, DP1], dpar[r, DP2]
                    d1[0, r], d2[0, r] = disturbance(tau, dkind, a1, a2, w1, w2, f1, f2, hold,
                                                     table, tstart[r], tlen[r])  # fmt: skip
                    d1[1, r], d2[1, r] = disturbance(t_mid, dkind, a1, a2, w1, w2, f1, f2, hold,
                                                     table, tstart[r], tlen[r])  # fmt: skip
                    d1[2, r], d2[2, r] = disturbance(t_end, dkind, a1, a2, w1, w2, f1, f2, hold,
                                                     table, tstart[r], tlen[r])  # fmt: skip
            for r in range(nr):
                zs[0, r] = x[r]
                zs[1, r] = y[r]
                zs[2, r] = th[r]
                zs[3, r] = sa[r]
                zs[4, r] = sb[r]
            for st in range(4):
                di = 0 if st == 0 else (1 if st < 3 else 2)
                for r in range(nr):
                    kx, ky, kt = unicycle_field(zs[2, r], v[r], om[r], d1[di, r], d2[di, r])
                    ks_[st, 0, r] = kx
                    ks_[st, 1, r] = ky
                    ks_[st, 2, r] = kt
                # ds_i/dt = lambda_i f(s_i) (Fleet.reference_rhs), in place. The first stage
                # is at the sample's states: their phases, speeds (19) and turn rates (21)
                # are the sample's, the same numbers (the consensus is evaluated again, as
                # the numpy engine does: a robot nobody hears has its phase rewound).
                at_sample = jsub == 0 and st == 0
                for kk in range(nr):
                    r = order[kk]
                    if at_sample:
                        ph = rs[REF_PHASE, r]
                    else:
                        ph = polar_phase(zs[3, r], zs[4, r], cx, cy, sgn)
                    cs[THETA, kk] = turn_nearest(ph, psi[kk]) + delta[kk]
                consensus_slots(cs, ci, nr, all_to_all, gain)
                for r in range(nr):
                    rx = zs[3, r] - cx
                    ry = zs[4, r] - cy
                    fx, fy = vdp_field(rx, ry, mu, eps, rho, sgn)
                    if at_sample:
                        vr_st = rs[REF_SPEED, r]
                        wr_st = rs[REF_TURN, r]
                    else:
                        vr_st = hypot(fx, fy)
                        wr_st = vdp_turn_rate(rx, ry, mu, eps, rho, sgn)
                    lam_st = time_scale(cs[U, r], mu, cmax, vr_st, wr_st, vmax, wmax)
                    if stage[r] == HOLD:
                        lam_st = 0.0
                    ks_[st, 3, r] = lam_st * fx
                    ks_[st, 4, r] = lam_st * fy
                if st < 3:
                    for c in range(5):
                        for r in range(nr):
                            z0 = x[r] if c == 0 else (y[r] if c == 1 else (
                                th[r] if c == 2 else (sa[r] if c == 3 else sb[r])))  # fmt: skip
                            if st < 2:
                                zs[c, r] = rk4_half(z0, ks_[st, c, r], h)
                            else:
                                zs[c, r] = rk4_full(z0, ks_[st, c, r], h)
            for r in range(nr):
                x[r] = rk4_combine(x[r], ks_[0, 0, r], ks_[1, 0, r], ks_[2, 0, r], ks_[3, 0, r], h)
                y[r] = rk4_combine(y[r], ks_[0, 1, r], ks_[1, 1, r], ks_[2, 1, r], ks_[3, 1, r], h)
                th[r] = rk4_combine(th[r], ks_[0, 2, r], ks_[1, 2, r], ks_[2, 2, r],
                                    ks_[3, 2, r], h)  # fmt: skip
                sa[r] = rk4_combine(sa[r], ks_[0, 3, r], ks_[1, 3, r], ks_[2, 3, r],
                                    ks_[3, 3, r], h)  # fmt: skip
                sb[r] = rk4_combine(sb[r], ks_[0, 4, r], ks_[1, 4, r], ks_[2, 4, r],
                                    ks_[3, 4, r], h)  # fmt: skip
        for r in range(nr):
            th[r] = wrap(th[r])
    diverged = status != STATUS_OK_CODE
    m_out[0] = NAN if diverged else final_gap
    if diverged or gap_err != gap_err or not gap_err <= SPACING_TOLERANCE_DEG:
        m_out[1] = NAN
    else:
        m_out[1] = 0.0 if last_bad < 0 else (last_bad + 1) * dt
    m_out[2] = NAN if diverged else final_ref
    m_out[3] = NAN if diverged else (min_dist if nr > 1 else INF)
    m_out[4] = n_coll
    m_out[5] = n_filtered / n_robot_samples
    m_out[6] = n_infeasible
    m_out[7] = lam_min if lam_min < INF else NAN
    m_out[8] = lam_max if lam_max > -INF else NAN
    m_out[9] = pk_slow if pk_slow > -INF else 0.0
    m_out[10] = pk_decel if pk_decel > -INF else 0.0
    m_out[11] = pk_cut if pk_cut > -INF else 0.0
    for r in range(nr):
        f_out[r, 0] = x[r]
        f_out[r, 1] = y[r]
        f_out[r, 2] = th[r]
        f_out[r, 3] = sa[r]
        f_out[r, 4] = sb[r]
    return status


def run_episodes(
    P,
    Q0,
    S0,
    ORDER,
    PSI0,
    DELTA,
    TARGET,
    DPAR,
    table,
    TSTART,
    TLEN,
    n,
    dt,
    sub,
    radius,
    M,
    F,
    STATUS,
):
    """Every episode (``prange`` is ``numba.prange`` when compiled); no record."""
    none = np.zeros((0, 0, N_RECORD))
    for e in prange(P.shape[0]):
        STATUS[e] = episode(
            P[e], Q0[e], S0[e], ORDER[e], PSI0[e], DELTA[e], TARGET[e], DPAR[e], table,
            TSTART[e], TLEN[e], n, dt, sub, radius, M[e], F[e], none,
        )  # fmt: skip


def run_episodes_serial(
    P, Q0, S0, ORDER, PSI0, DELTA, TARGET, DPAR, table, TSTART, TLEN, n, dt, sub, radius, M, F,
    STATUS,
):  # fmt: skip
    """Every episode in turn on the calling thread (its own function, so that numba's
    cache never hands the parallel kernel to a caller that asked for one thread)."""
    none = np.zeros((0, 0, N_RECORD))
    for e in range(P.shape[0]):
        STATUS[e] = episode(
            P[e], Q0[e], S0[e], ORDER[e], PSI0[e], DELTA[e], TARGET[e], DPAR[e], table,
            TSTART[e], TLEN[e], n, dt, sub, radius, M[e], F[e], none,
        )  # fmt: skip


prange = range
episode = run_episode
