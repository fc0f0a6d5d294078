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
functions) and the fleet's, each the one function the numpy loop calls: the CBF filter
(:func:`ringnav.fleet.safety.filter_inputs`), the consensus
(:func:`ringnav.fleet.phase.consensus_slots`), the joins and admission
(:func:`ringnav.fleet.model.join_step`, :func:`~ringnav.fleet.model.admit`), the re-timed
references and the coupled reference rate (:func:`~ringnav.fleet.model.scale`,
:func:`~ringnav.fleet.model.retime`, :func:`~ringnav.fleet.model.reference_rate`), the start
(:func:`~ringnav.fleet.model.start_joins_stage`) and the health check
(:func:`~ringnav.fleet.model.healthy`). What this module adds is the time loop, its state
and scratch (:class:`Work`) and the order of the steps. The numpy loop stays the
reference; ``tests/fleet/test_fleet_kernel.py`` checks the kernel against it and
``tests/fleet/test_fleet_one_source.py`` that a mutation of each model function moves both.

The fleet metrics of :func:`ringnav.fleet.metrics.fleet_metrics` are streamed
sample by sample (:data:`KERNEL_METRICS`) with the metrics' own formulas
(:func:`ringnav.fleet.metrics.gap_error`, ``in_contact``, ``circulates``, ...); no time
series is stored unless a record array is given (the agreement test's). Pairs of robots
whose projection points are farther apart than ``D + 2 |z|max / gamma`` are culled before
the filter's rows are built: no input in the box can bring such a pair's barrier
condition into play (the numpy filter drops the same rows).

Plain Python on numpy arrays; :mod:`ringnav.fleet.kernel_numba` compiles it with
the numpy loop's own elementary functions (:func:`ringnav.core.elementary.rebind`).
"""

from __future__ import annotations

import math
from dataclasses import astuple, fields, make_dataclass
from typing import Any, NamedTuple

import numpy as np

from ringnav.batch.closed_loop import disturbance
from ringnav.controllers.base import limit_inputs
from ringnav.controllers.errors import tracking_errors
from ringnav.controllers.law import sliding_mode_inputs
from ringnav.controllers.sliding_mode import SlidingModeGains
from ringnav.core.elementary import hypot, isfinite, wrap
from ringnav.fleet.metrics import (
    SPACING_TOLERANCE_DEG,
    STREAMED_FLEET_METRICS,
    circulates,
    contact_bound,
    deceleration,
    gap_error,
    in_contact,
    slowdown,
    speed_cut,
)
from ringnav.fleet.model import (
    ADMITTED,
    HOLD,
    Fleet,
    FleetParams,
    admit,
    healthy,
    join_step,
    oscillator_field,
    reference_rate,
    retime,
    scale,
    scaled_field,
    start_joins_stage,
)
from ringnav.fleet.phase import (
    SLOTS,
    THETA,
    U,
    W,
    consensus_slots,
    heard_links,
    polar_phase,
    turn_nearest,
)
from ringnav.fleet.safety import N_FILTER_ROWS, SafetyFilter, filter_inputs
from ringnav.fleet.simulate import FLEET_SIGNALS
from ringnav.plants.unicycle import unicycle_field
from ringnav.references.vdp import vdp_signals
from ringnav.sim.rk4 import rk4_combine, rk4_full, rk4_half, rk4_stage_times

TWO_PI = 2.0 * math.pi
NAN = math.nan
INF = math.inf
DEG = 180.0 / math.pi


#: The law's gains, read by name: the fields of
#: :class:`~ringnav.controllers.sliding_mode.SlidingModeGains`.
GAIN_FIELDS: tuple[str, ...] = tuple(f.name for f in fields(SlidingModeGains))
#: The fleet's numbers beyond :class:`~ringnav.fleet.model.FleetParams`: the float fields of
#: :class:`~ringnav.fleet.model.Fleet` it does not have (the footprint ``radius``, the input
#: limits), each taking the fleet's value (:func:`ringnav.fleet.batch.pack_episode`).
FLEET_FIELDS: tuple[str, ...] = tuple(
    f.name for f in fields(Fleet) if f.type == "float" and f.name not in FleetParams._fields
)
#: The CBF filter's: the fields of :class:`~ringnav.fleet.safety.SafetyFilter` that are not
#: the fleet's (its input box is the fleet's input limits).
FILTER_FIELDS: tuple[str, ...] = tuple(
    f.name for f in fields(SafetyFilter) if f.name not in {g.name for g in fields(Fleet)}
)
#: Codes of the choices and their numbers: the law's sign mode and ``phi``, ``filter_on``
#: (1.0 when on), the disturbance's (``dist_kind`` a code of :mod:`ringnav.batch.layout`,
#: ``hold``).
CODE_FIELDS: tuple[str, ...] = ("sign_mode", "phi", "filter_on", "dist_kind", "hold")
#: The kernel's numbers beyond those of the model functions
#: (:class:`~ringnav.fleet.model.FleetParams`).
KERNEL_FIELDS: tuple[str, ...] = (*GAIN_FIELDS, *FLEET_FIELDS, *FILTER_FIELDS, *CODE_FIELDS)

#: The numbers of one episode that are not per robot: the kernel's parameter record. Its
#: fields are the layout (:data:`PARAMS_DTYPE` is made from them) and the kernel reads
#: each by its name (``p.mu``): those of :class:`~ringnav.fleet.model.FleetParams`
#: (the model functions read them by the same names in the numpy loop), then
#: :data:`KERNEL_FIELDS`, each made from a field of the model's dataclasses.
EpisodeParams: Any = make_dataclass(
    "EpisodeParams",
    [(name, float) for name in (*FleetParams._fields, *KERNEL_FIELDS)],
    frozen=True, slots=True, kw_only=True,
)  # fmt: skip
EpisodeParams.__module__ = __name__


#: The parameter record's layout, one float64 a field of :class:`EpisodeParams`.
PARAMS_DTYPE = np.dtype([(f.name, np.float64) for f in fields(EpisodeParams)])


def param_record(params: Any) -> np.record:
    """``params`` as one record of :data:`PARAMS_DTYPE` (its fields read as attributes)."""
    return np.rec.array([astuple(params)], dtype=PARAMS_DTYPE)[0]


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


class EpisodeArrays(NamedTuple):
    """One episode's arrays (robot order), or those of a batch of episodes stacked on a
    leading axis (:func:`run_episodes`; ``table`` is then every episode's, concatenated,
    and ``tstart`` offset into it): the start poses ``q0`` ``(N, 3)`` and oscillator states
    ``s0`` ``(N, 2)``; the slots ``order``, ``psi0``, ``delta`` of
    :meth:`ringnav.fleet.model.Fleet.slots` and the target gaps ``target``; the robots'
    disturbances ``dpar`` ``(N, 6)`` (columns ``DA1`` ...), ``table`` (random ones) and
    ``tstart``, ``tlen`` ``(N,)`` (each robot's rows of ``table``)."""

    q0: Any
    s0: Any
    order: Any
    psi0: Any
    delta: Any
    target: Any
    dpar: Any
    table: Any
    tstart: Any
    tlen: Any


class Timing(NamedTuple):
    """The time grid of an episode: ``n`` samples after the first, ``dt`` s apart, with
    ``sub`` RK4 steps each; ``radius``, m: a robot farther from the origin has diverged."""

    n: int
    dt: float
    sub: int
    radius: float


# Rows of the state ``z``: each robot's pose and its oscillator's state.
Z_X, Z_Y, Z_TH, Z_SA, Z_SB = range(5)
# Rows of the per-robot sample signals ``u``: the time scaling, the re-timed reference's
# speed and turn rate, the previous sample's reference speed, the join weight, the join
# time (NaN: not yet) and the admission lead. The inputs are ``un`` (the law's, limited)
# and ``uf`` (filtered), rows ``V_IN, W_IN``; the filter's flags and who circulates are
# the rows ``CHANGED, INFEASIBLE, CIRC`` of ``flags``.
U_LAM, U_VR, U_WR, U_PREV_VR, U_HEARD, U_JOINED, U_LEAD = range(7)
V_IN, W_IN = 0, 1
CHANGED, INFEASIBLE, CIRC = 0, 1, 2
# Rows of the coupling ``cs`` beyond the consensus' (THETA, W, U of
# :mod:`ringnav.fleet.phase`): the references' ring phase, speed (19) and turn rate (21)
# at the sample (the first RK4 stage's too), the continuous slot phases and the slots'
# offsets (slot order), the robots' ring phases (robot order; the metrics'). ``ci`` has
# the consensus' rows (AHEAD, BEHIND, SLOTS) and the admission stage (robot order).
REF_PHASE, REF_SPEED, REF_TURN, PSI, DELTA, ROBOT_PHASE = 3, 4, 5, 6, 7, 8
STAGE = 3
# Entries of the streamed metrics' state ``ms`` (see :func:`stream_gaps` ...).
(
    M_LAST_BAD, M_GAP, M_FINAL_GAP, M_FINAL_REF, M_MIN_D2, M_MIN_DIST, M_COLL, M_FILTERED,
    M_INFEASIBLE, M_SAMPLES, M_LAM_MIN, M_LAM_MAX, M_SLOW, M_DECEL, M_CUT,
) = range(15)  # fmt: skip


class Work(NamedTuple):
    """An episode's state and scratch, made by :func:`start_episode`: the state ``z``
    ``(5, N)`` (rows ``Z_X`` ...), the sample signals ``u`` ``(7, N)`` (rows ``U_LAM`` ...),
    the law's and the filtered inputs ``un``, ``uf`` ``(2, N)``, the ``flags`` ``(3, N)``
    and the filter's scratch ``fs``, ``fr``; the coupling ``cs`` ``(9, N)`` and ``ci``
    ``(4, N)`` (rows ``REF_PHASE`` ..., ``STAGE``); the RK4 stages ``zs``, ``ks`` and the
    disturbances ``dd`` ``(2, 3, N)``; the metrics' contact flags ``inside`` and state
    ``ms`` (entries ``M_LAST_BAD`` ...). The kernel's steps take the arrays they use, not
    this record: numba counts a reference of every array handed to an inlined function
    (two atomic operations a call), so each step is handed only its own."""

    z: Any
    u: Any
    un: Any
    uf: Any
    flags: Any
    fs: Any
    fr: Any
    cs: Any
    ci: Any
    zs: Any
    ks: Any
    dd: Any
    inside: Any
    ms: Any


def start_episode(p, ep):
    """The :class:`Work` of an episode at its start, and whether admission runs (a reference
    starts off the ring and ``hold_gap > 0``: :meth:`ringnav.fleet.model.Fleet.admission_start`)."""
    nr = ep.q0.shape[0]
    w = Work(
        z=np.empty((5, nr)), u=np.zeros((7, nr)), un=np.empty((2, nr)), uf=np.empty((2, nr)),
        flags=np.zeros((3, nr), dtype=np.bool_), fs=np.empty((4, nr)),
        fr=np.zeros((N_FILTER_ROWS, nr + 4)), cs=np.empty((9, nr)),
        ci=np.empty((4, nr), dtype=np.int64), zs=np.empty((5, nr)), ks=np.empty((4, 5, nr)),
        dd=np.zeros((2, 3, nr)), inside=np.zeros((nr, nr), dtype=np.bool_), ms=np.zeros(15),
    )  # fmt: skip
    admitting = False
    for r in range(nr):
        w.z[Z_X, r], w.z[Z_Y, r], w.z[Z_TH, r] = ep.q0[r, 0], ep.q0[r, 1], ep.q0[r, 2]
        w.z[Z_SA, r], w.z[Z_SB, r] = ep.s0[r, 0], ep.s0[r, 1]
        w.ci[SLOTS, r] = ep.order[r]
        w.cs[PSI, r] = ep.psi0[r]
        w.cs[DELTA, r] = ep.delta[r]
        # Joined and admitted from the start, or not (Fleet.joined_start, .admission_start).
        joined_at, stage = start_joins_stage(ep.s0[r, 0], ep.s0[r, 1], p)
        w.u[U_JOINED, r] = joined_at
        w.ci[STAGE, r] = stage
        admitting = admitting or stage != ADMITTED
    ms = w.ms
    ms[M_LAST_BAD] = -1.0
    ms[M_FINAL_GAP] = ms[M_FINAL_REF] = NAN
    ms[M_MIN_D2] = ms[M_MIN_DIST] = ms[M_LAM_MIN] = INF
    ms[M_LAM_MAX] = ms[M_SLOW] = ms[M_DECEL] = ms[M_CUT] = -INF
    return w, admitting


def sample_inputs(p, k, dt, z, u, un, cs, ci, rec):
    """The references re-timed by the consensus (:func:`ringnav.fleet.phase.time_scale`;
    ``lambda = 0`` for a held one), the errors (22), the law (26)-(27) and the input limits
    at sample ``k``: ``u``'s rows ``U_LAM`` to ``U_WR`` and ``un``, and into ``rec`` the
    reference and the errors when recording."""
    nr = z.shape[1]
    vlim, wlim = p.v_limit, p.omega_limit
    limited = vlim > 0.0 or wlim > 0.0
    for kk in range(nr):
        cs[THETA, kk] = cs[PSI, kk] + cs[DELTA, kk]
    heard_links(cs, ci, nr)
    consensus_slots(cs, ci, nr, p.all_to_all > 0.5, p.gain)
    for r in range(nr):
        xr, yr, thr, vr0, wr0 = vdp_signals(z[Z_SA, r], z[Z_SB, r], p.cx, p.cy, p.mu, p.eps,
                                            p.rho, p.sign)  # fmt: skip
        cs[REF_SPEED, r] = vr0
        cs[REF_TURN, r] = wr0
        lam = scale(cs[U, r], ci[STAGE, r] == HOLD, vr0, wr0, p)  # 0: waits for admission
        vr, wr = retime(lam, vr0, wr0)
        u[U_LAM, r] = lam
        u[U_VR, r] = vr
        u[U_WR, r] = wr
        e1, e2, e3 = tracking_errors(z[Z_X, r], z[Z_Y, r], z[Z_TH, r], xr, yr, thr)
        if rec.shape[0] > 0:
            rec[k, r, R_XR], rec[k, r, R_YR] = xr, yr
            # the record's headings are continuous, as the numpy loop's
            thr_c = thr if k == 0 else turn_nearest(thr, rec[k - 1, r, R_THETAR])
            rec[k, r, R_THETAR] = thr_c
            rec[k, r, R_E1], rec[k, r, R_E2], rec[k, r, R_E3] = e1, e2, e3
        vv, ww = sliding_mode_inputs(e1, e2, e3, u[U_VR, r], u[U_WR, r], p.k1, p.k2, p.k3,
                                     p.ks, p.sign_mode, p.phi, dt)  # fmt: skip
        if limited:
            vv, ww = limit_inputs(vv, ww, vlim, wlim, 0.0, 1.0, 1.0)
        un[V_IN, r] = vv
        un[W_IN, r] = ww


def safe_inputs(p, z, un, uf, flags, fs, fr):
    """The CBF filter (:func:`ringnav.fleet.safety.filter_inputs`, the poses the first rows
    of ``z``, its numbers read from ``p`` by name) of the law's inputs ``un``: ``uf`` and
    the ``flags``."""
    if p.filter_on > 0.5:
        filter_inputs(z, un, p, uf, flags, fs, fr)
    else:
        for r in range(z.shape[1]):
            uf[V_IN, r] = un[V_IN, r]
            uf[W_IN, r] = un[W_IN, r]
            flags[CHANGED, r] = False
            flags[INFEASIBLE, r] = False


def ring_phases(p, a_, b_, out):
    """The ring phases of the points ``(a_, b_)`` (robot order) into ``out``, rad."""
    for r in range(a_.shape[0]):
        out[r] = polar_phase(a_[r], b_[r], p.cx, p.cy, p.sign)


def largest_gap_error(phase, order, target):
    """The largest ``|wrap(psi_a - psi_b - target)|`` over neighbouring slots of the ring
    phases ``phase`` (robot order), rad; 0 for one robot (the gap error of ``fleet_metrics``)."""
    nr = phase.shape[0]
    worst = 0.0
    if nr > 1:
        for kk in range(nr):
            a = order[kk - 1] if kk > 0 else order[nr - 1]
            b = order[kk]
            e = abs(gap_error(phase[a], phase[b], target[kk]))
            worst = e if not e <= worst else worst
    return worst


def stream_gaps(p, k, z, order, target, cs, ms):
    """The robots' largest gap error of sample ``k``, deg, and the last sample outside the
    spacing tolerance, into ``ms`` (their ring phases into ``cs[ROBOT_PHASE]``)."""
    ring_phases(p, z[Z_X], z[Z_Y], cs[ROBOT_PHASE])
    gap_err = largest_gap_error(cs[ROBOT_PHASE], order, target) * DEG
    ms[M_GAP] = gap_err
    if not gap_err <= SPACING_TOLERANCE_DEG:
        ms[M_LAST_BAD] = k


def stream_pairs(p, k, z, inside, ms):
    """The closest pair and the collision onsets of sample ``k``, into ``ms``."""
    nr = z.shape[1]
    bound = contact_bound(p.radius)
    for i in range(nr):
        for j in range(i + 1, nr):
            dx = z[Z_X, i] - z[Z_X, j]
            dy = z[Z_Y, i] - z[Z_Y, j]
            dd2, now = in_contact(dx, dy, bound)
            if not dd2 >= ms[M_MIN_D2]:  # the square root only for a new closest pair
                ms[M_MIN_D2] = dd2
                ms[M_MIN_DIST] = hypot(dx, dy)
            if now and (k == 0 or not inside[i, j]):
                ms[M_COLL] += 1.0
            inside[i, j] = now


def stream_robots(p, k, dt, z, u, un, uf, flags, ms):
    """Sample ``k``'s filter counts, time scalings and the circulating robots' slow-down,
    deceleration and filter cut, into ``ms``."""
    for r in range(z.shape[1]):
        ms[M_SAMPLES] += 1.0
        ms[M_FILTERED] += 1.0 if flags[CHANGED, r] else 0.0
        ms[M_INFEASIBLE] += 1.0 if flags[INFEASIBLE, r] else 0.0
        if isfinite(u[U_LAM, r]):
            ms[M_LAM_MIN] = min(ms[M_LAM_MIN], u[U_LAM, r])
            ms[M_LAM_MAX] = max(ms[M_LAM_MAX], u[U_LAM, r])
        circ = circulates(z[Z_X, r], z[Z_Y, r], z[Z_SA, r], z[Z_SB, r], u[U_HEARD, r], p)
        if circ:
            slow = slowdown(u[U_VR, r], p.mu, p.rho)
            cut = speed_cut(un[V_IN, r], uf[V_IN, r])
            if isfinite(slow):
                ms[M_SLOW] = max(ms[M_SLOW], slow)
            if isfinite(cut):
                ms[M_CUT] = max(ms[M_CUT], cut)
            if k > 0 and flags[CIRC, r]:
                decel = deceleration(u[U_VR, r], u[U_PREV_VR, r], k * dt, (k - 1) * dt)
                if isfinite(decel):
                    ms[M_DECEL] = max(ms[M_DECEL], decel)
        flags[CIRC, r] = circ
        u[U_PREV_VR, r] = u[U_VR, r]


def record_sample(p, ep, k, t, w, rec):
    """Sample ``k``'s robot signals into ``rec`` (:data:`RECORD_SIGNALS`; the reference and
    errors are written by :func:`sample_inputs`)."""
    z, u = w.z, w.u
    for r in range(z.shape[1]):
        rec[k, r, R_X] = z[Z_X, r]
        rec[k, r, R_Y] = z[Z_Y, r]
        rec[k, r, R_THETA] = (
            z[Z_TH, r] if k == 0 else turn_nearest(z[Z_TH, r], rec[k - 1, r, R_THETA])
        )
        rec[k, r, R_VR] = u[U_VR, r]
        rec[k, r, R_WR] = u[U_WR, r]
        rec[k, r, R_V] = w.uf[V_IN, r]
        rec[k, r, R_W] = w.uf[W_IN, r]
        dd1, dd2 = robot_disturbance(p, ep, r, t)
        rec[k, r, R_D1] = dd1
        rec[k, r, R_D2] = dd2
        rec[k, r, R_LAMBDA] = u[U_LAM, r]
        rec[k, r, R_VNOM] = w.un[V_IN, r]
        rec[k, r, R_WNOM] = w.un[W_IN, r]
        rec[k, r, R_FILTERED] = 1.0 if w.flags[CHANGED, r] else 0.0
        rec[k, r, R_INFEASIBLE] = 1.0 if w.flags[INFEASIBLE, r] else 0.0
        rec[k, r, R_HEARD] = u[U_HEARD, r]


def robot_disturbance(p, ep, r, t):
    """Robot ``r``'s matched disturbance ``(d1, d2)`` at ``t``
    (:func:`ringnav.batch.closed_loop.disturbance` of its row of ``ep.dpar``)."""
    dp = ep.dpar
    return disturbance(t, p.dist_kind, dp[r, DA1], dp[r, DA2], dp[r, DW1], dp[r, DW2],
                       dp[r, DP1], dp[r, DP2], p.hold, ep.table, ep.tstart[r],
                       ep.tlen[r])  # fmt: skip


def stage_disturbances(p, ep, tau, h, dd):
    """Each robot's disturbance at the RK4 stage times of a step of ``h`` s from ``tau``,
    into ``dd`` ``(2, 3, N)``."""
    t_mid, t_end = rk4_stage_times(tau, h)
    for r in range(dd.shape[2]):
        dd[0, 0, r], dd[1, 0, r] = robot_disturbance(p, ep, r, tau)
        dd[0, 1, r], dd[1, 1, r] = robot_disturbance(p, ep, r, t_mid)
        dd[0, 2, r], dd[1, 2, r] = robot_disturbance(p, ep, r, t_end)


def alive(z, uf, radius):
    """Every robot's state and inputs finite and within ``radius`` of the origin."""
    ok = True
    for r in range(z.shape[1]):
        q = (z[Z_X, r], z[Z_Y, r], z[Z_TH, r])
        ok = ok and healthy(q, (z[Z_SA, r], z[Z_SB, r]), (uf[V_IN, r], uf[W_IN, r]), radius)
    return ok


def stage_rates(p, st, at_sample, zs, ks, uf, dd, cs, ci):
    """The derivatives of RK4 stage ``st`` at the states ``zs`` into ``ks[st]``: the
    unicycles (1)-(3) with the inputs ``uf`` held and ``ds_i/dt = lambda_i f(s_i)``
    (:func:`ringnav.fleet.model.reference_rate`, the numpy loop's
    :meth:`~ringnav.fleet.model.Fleet.reference_rhs`). ``at_sample``: the first stage of a
    sample, whose phases, speeds (19) and turn rates (21) are the sample's (the consensus is
    evaluated again, as the numpy engine does: a robot nobody hears has its phase rewound)."""
    cx, cy, sgn = p.cx, p.cy, p.sign
    nr = zs.shape[1]
    di = 0 if st == 0 else (1 if st < 3 else 2)
    for r in range(nr):
        kx, ky, kt = unicycle_field(zs[Z_TH, r], uf[V_IN, r], uf[W_IN, r], dd[0, di, r],
                                    dd[1, di, r])  # fmt: skip
        ks[st, Z_X, r] = kx
        ks[st, Z_Y, r] = ky
        ks[st, Z_TH, r] = kt
    for kk in range(nr):
        r = ci[SLOTS, kk]
        ph = cs[REF_PHASE, r] if at_sample else polar_phase(zs[Z_SA, r], zs[Z_SB, r], cx, cy, sgn)
        cs[THETA, kk] = turn_nearest(ph, cs[PSI, kk]) + cs[DELTA, kk]
    consensus_slots(cs, ci, nr, p.all_to_all > 0.5, p.gain)
    for r in range(nr):
        held = ci[STAGE, r] == HOLD
        if at_sample:  # the sample's speed and turn rate: the same numbers, computed once
            fx, fy = oscillator_field(zs[Z_SA, r], zs[Z_SB, r], p)
            ka, kb = scaled_field(fx, fy, cs[U, r], held, cs[REF_SPEED, r], cs[REF_TURN, r], p)
        else:
            ka, kb = reference_rate(zs[Z_SA, r], zs[Z_SB, r], cs[U, r], held, p)
        ks[st, Z_SA, r] = ka
        ks[st, Z_SB, r] = kb


def stage_states(z, zs, ks, st, h):
    """The states ``zs`` of the RK4 stage after ``st`` (< 3) from ``z`` and ``ks[st]``."""
    for c in range(5):
        for r in range(z.shape[1]):
            if st < 2:
                zs[c, r] = rk4_half(z[c, r], ks[st, c, r], h)
            else:
                zs[c, r] = rk4_full(z[c, r], ks[st, c, r], h)


def rk4_step(p, h, first, z, zs, ks, uf, dd, cs, ci):
    """One RK4 step of ``h`` s of the robots and the coupled references, the inputs held
    (``first``: the step that starts at the sample; the disturbances ``dd`` at its stage
    times, :func:`stage_disturbances`)."""
    nr = z.shape[1]
    for c in range(5):
        for r in range(nr):
            zs[c, r] = z[c, r]
    for st in range(4):
        stage_rates(p, st, first and st == 0, zs, ks, uf, dd, cs, ci)
        if st < 3:
            stage_states(z, zs, ks, st, h)
    for c in range(5):
        for r in range(nr):
            z[c, r] = rk4_combine(z[c, r], ks[0, c, r], ks[1, c, r], ks[2, c, r], ks[3, c, r], h)


def wrap_headings(z):
    """The robots' headings wrapped to ``(-pi, pi]`` after a sample's RK4 steps."""
    for r in range(z.shape[1]):
        z[Z_TH, r] = wrap(z[Z_TH, r])


def finish_metrics(ms, diverged, single, dt, m_out):
    """The metrics row ``m_out`` (:data:`KERNEL_METRICS`) from the streamed state ``ms``."""
    gap_err = ms[M_GAP]
    m_out[0] = NAN if diverged else ms[M_FINAL_GAP]
    if diverged or gap_err != gap_err or not gap_err <= SPACING_TOLERANCE_DEG:
        m_out[1] = NAN
    else:
        m_out[1] = 0.0 if ms[M_LAST_BAD] < 0.0 else (ms[M_LAST_BAD] + 1.0) * dt
    m_out[2] = NAN if diverged else ms[M_FINAL_REF]
    m_out[3] = NAN if diverged else (INF if single else ms[M_MIN_DIST])
    m_out[4] = ms[M_COLL]
    m_out[5] = ms[M_FILTERED] / ms[M_SAMPLES]
    m_out[6] = ms[M_INFEASIBLE]
    m_out[7] = ms[M_LAM_MIN] if ms[M_LAM_MIN] < INF else NAN
    m_out[8] = ms[M_LAM_MAX] if ms[M_LAM_MAX] > -INF else NAN
    m_out[9] = ms[M_SLOW] if ms[M_SLOW] > -INF else 0.0
    m_out[10] = ms[M_DECEL] if ms[M_DECEL] > -INF else 0.0
    m_out[11] = ms[M_CUT] if ms[M_CUT] > -INF else 0.0


def run_episode(p, ep, timing, m_out, f_out, rec):
    """Simulate one episode (:class:`EpisodeArrays` ``ep``, parameter record ``p``, the
    :class:`Timing`); write its metrics row ``m_out`` (:data:`KERNEL_METRICS`) and final
    states ``f_out`` ``(N, 5)``; return its status code. ``rec`` ``(n + 1, N, N_RECORD)``
    receives :data:`RECORD_SIGNALS` when it has rows (else nothing).

    Each sample: the slot phases and joins (:func:`ringnav.fleet.model.join_step`; ``ep``
    has the fields of :class:`ringnav.fleet.model.Slots`), admission
    (:func:`ringnav.fleet.model.admit`), the inputs (:func:`sample_inputs`,
    :func:`safe_inputs`), the metrics (:func:`stream_gaps`, :func:`stream_pairs`,
    :func:`stream_robots`), then ``sub`` RK4 steps (:func:`rk4_step`) with the inputs held.
    """
    n, dt, sub = timing.n, timing.dt, timing.sub
    nr = ep.q0.shape[0]
    h = dt / sub
    w, admitting = start_episode(p, ep)
    z, u, un, uf, flags, fs, fr, cs, ci, zs, ks, dd, inside, ms = w
    status = STATUS_OK_CODE
    for k in range(n + 1):
        t = k * dt
        join_step(t, z[Z_SA], z[Z_SB], ep, cs[PSI], u[U_JOINED], u[U_HEARD], cs[W],
                  cs[REF_PHASE], p)  # fmt: skip
        # Admission (Fleet.admit): who holds off the ring, who is released into its slot.
        if admitting:
            admitting = admit(z[Z_SA], z[Z_SB], cs[PSI], ep.delta, ep.order, u[U_HEARD],
                              ci[STAGE], u[U_LEAD], p, nr)  # fmt: skip
        sample_inputs(p, k, dt, z, u, un, cs, ci, rec)
        safe_inputs(p, z, un, uf, flags, fs, fr)
        stream_gaps(p, k, z, ep.order, ep.target, cs, ms)
        stream_pairs(p, k, z, inside, ms)
        stream_robots(p, k, dt, z, u, un, uf, flags, ms)
        if rec.shape[0] > 0:
            record_sample(p, ep, k, t, w, rec)
        if not alive(z, uf, timing.radius):
            status = STATUS_DIVERGED_CODE
            break
        if k == n:
            ms[M_FINAL_GAP] = ms[M_GAP]
            ring_phases(p, z[Z_SA], z[Z_SB], cs[ROBOT_PHASE])
            ms[M_FINAL_REF] = largest_gap_error(cs[ROBOT_PHASE], ep.order, ep.target) * DEG
            break
        for jsub in range(sub):
            if p.dist_kind != 0.0:
                stage_disturbances(p, ep, t + jsub * h, h, dd)
            rk4_step(p, h, jsub == 0, z, zs, ks, uf, dd, cs, ci)
        wrap_headings(z)
    finish_metrics(ms, status != STATUS_OK_CODE, nr == 1, dt, m_out)
    for c in range(5):
        for r in range(nr):
            f_out[r, c] = z[c, r]
    return status


def episode_arrays(EP, e):
    """Episode ``e``'s :class:`EpisodeArrays` of the stacked ones ``EP``."""
    return EpisodeArrays(
        EP.q0[e], EP.s0[e], EP.order[e], EP.psi0[e], EP.delta[e], EP.target[e], EP.dpar[e],
        EP.table, EP.tstart[e], EP.tlen[e],
    )  # fmt: skip


def run_episodes(P, EP, timing, M, F, STATUS):
    """Every episode of the stacked :class:`EpisodeArrays` ``EP`` (``prange`` is
    ``numba.prange`` when compiled); no record."""
    none = np.zeros((0, 0, N_RECORD))
    for e in prange(P.shape[0]):
        STATUS[e] = episode(P[e], episode_arrays(EP, e), timing, M[e], F[e], none)


def run_episodes_serial(P, EP, timing, M, F, STATUS):
    """Every episode in turn on the calling thread (its own function, so that numba's
    cache never hands the parallel kernel to a caller that asked for one thread)."""
    none = np.zeros((0, 0, N_RECORD))
    for e in range(P.shape[0]):
        STATUS[e] = episode(P[e], episode_arrays(EP, e), timing, M[e], F[e], none)


prange = range
episode = run_episode
