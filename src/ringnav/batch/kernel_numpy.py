"""The batch kernel in numpy: members on the leading axis, the time loop in Python.

It calls the same model formulas as :func:`ringnav.batch.scalar.run_member`
(references, errors (22), law (26)-(27), unicycle (1)-(3), the RK4 tableau,
the streamed metrics), on arrays with one value per member, so both kernels
(and the single-run engine) agree to rounding. Members of different kinds
(the VdP reference or a registered kind's formulas, sign mode, disturbance) are
evaluated side by side and selected with ``numpy.where``; a member of a code
without formulas (refused before it gets here) would get NaN.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from ringnav.batch import layout as L
from ringnav.batch.closed_loop import healthy
from ringnav.batch.pack import BatchInputs
from ringnav.controllers.base import limit_inputs
from ringnav.controllers.errors import tracking_errors
from ringnav.controllers.law import sliding_mode_inputs
from ringnav.controllers.observer import observer_inputs
from ringnav.core.elementary import atan2, hypot, wrap
from ringnav.metrics.stream import (
    finish_metrics,
    metrics_clock,
    metrics_init,
    metrics_ring,
    metrics_update,
)
from ringnav.plants.disturbances import hold_index, sinusoid
from ringnav.plants.unicycle import unicycle_field
from ringnav.references.base import FloatArray
from ringnav.references.exit import exit_crossed, exit_field, exit_signals
from ringnav.references.governor import governor_scale
from ringnav.references.lanes import lane_radius, lane_turn_rate
from ringnav.references.registry import KernelKind, kernel_kinds
from ringnav.references.vdp import vdp_field, vdp_signals, vdp_turn_rate
from ringnav.sim.rk4 import rk4_combine, rk4_full, rk4_half, rk4_stage_times


def _move(
    step: Any, z: tuple[Any, ...], k: tuple[Any, ...], h: float
) -> tuple[Any, Any, Any, Any, Any]:
    """The stage argument ``(theta, sa, sb, exit heading, exit arc)`` (x and y do not
    enter the derivatives)."""
    a, b, c, d, e = (step(z[i], k[i], h) for i in range(2, 7))
    return a, b, c, d, e


def run_numpy(inputs: BatchInputs, *, radius: float | None = None) -> tuple[FloatArray, FloatArray]:
    """Simulate every valid member; return the metrics ``(N, N_METRICS)`` and final states.

    Refused members (``inputs.valid`` false) get NaN metrics and zero final states.
    """
    with np.errstate(all="ignore"):
        return _run(inputs, radius if radius is not None else inputs.config.divergence_radius)


@dataclass(frozen=True, slots=True, kw_only=True)
class _Members:
    """Every member's parameters as arrays ``(N,)`` (selected where a kind does not use
    them), and whether any member uses each optional part."""

    n: int
    vdp: Any
    #: ``(where, formulas, a)`` of each registered kind in the batch.
    kinds: tuple[tuple[Any, KernelKind, tuple[Any, ...]], ...]
    phase: Any
    gov: Any
    any_gov: bool
    vmax: Any
    wmax: Any
    mu: Any
    eps: Any
    rho: Any
    lane: Any
    any_lane: bool
    lane_dur: Any
    starts: tuple[Any, ...]
    radii: tuple[Any, ...]
    cx: Any
    cy: Any
    sgn: Any
    law: tuple[Any, Any, Any, Any, Any, Any]
    obs: Any
    any_obs: bool
    gain: Any
    lim: tuple[Any, ...]
    lim_on: Any
    any_lim: bool
    dist: tuple[Any, Any, Any, Any, Any, Any]
    is_sin: Any
    is_rand: Any
    is_none: Any
    hold: Any
    table: tuple[Any, Any, Any]
    ring: Any
    ex_on: Any
    any_exit: bool
    angle: Any
    after: Any
    ramp: Any


def _members(inputs: BatchInputs) -> _Members:
    """The :class:`_Members` of a packed batch."""
    P = inputs.params
    rho = P[:, L.RHO]
    lane = P[:, L.REF_KIND] == L.REF_LANES
    radii = tuple(np.where(lane, P[:, L.LANE_R + i], rho) for i in range(L.MAX_LANES))
    mode = P[:, L.SIGN_MODE]
    gov = P[:, L.REF_KIND] == L.REF_GOVERNED
    lim = tuple(P[:, c] for c in (L.LIM_V, L.LIM_W, L.LIM_WHEEL, L.LIM_HALF, L.LIM_RADIUS))
    lim_on = (lim[0] > 0) | (lim[1] > 0) | (lim[2] > 0)
    dkind = P[:, L.DIST_KIND]
    is_rand = dkind == L.DIST_RANDOM
    ex_on = P[:, L.EXIT_ON] > 0.5
    code = P[:, L.REF_KIND]
    kinds = tuple(
        (code == c, k, L.kind_args_of(k, P)) for c, k in kernel_kinds().items() if np.any(code == c)
    )
    return _Members(
        n=P.shape[0],
        vdp=np.isin(code, tuple(L.VDP_CODES)),
        kinds=kinds,
        phase=L.phase_members(code),
        gov=gov,
        any_gov=bool(np.any(gov)),
        vmax=P[:, L.VMAX],
        wmax=P[:, L.WMAX],
        mu=P[:, L.MU],
        eps=P[:, L.EPS],
        rho=rho,
        lane=lane,
        any_lane=bool(np.any(lane)),
        lane_dur=np.where(lane, P[:, L.LANE_DUR], 1.0),
        starts=tuple(P[:, L.LANE_T + i] for i in range(L.MAX_LANES)),
        radii=radii,
        cx=P[:, L.CX],
        cy=P[:, L.CY],
        sgn=P[:, L.DSIGN],
        law=(P[:, L.K1], P[:, L.K2], P[:, L.K3], P[:, L.KS], mode, P[:, L.PHI]),
        obs=mode == L.SIGN_OBSERVER,
        any_obs=bool(np.any(mode == L.SIGN_OBSERVER)),
        gain=P[:, L.OBS],
        lim=(*lim[:4], np.where(lim_on, lim[4], 1.0)),
        lim_on=lim_on,
        any_lim=bool(np.any(lim_on)),
        dist=(P[:, L.A1], P[:, L.A2], P[:, L.W1], P[:, L.W2], P[:, L.P1], P[:, L.P2]),
        is_sin=dkind == L.DIST_SINUSOID,
        is_rand=is_rand,
        is_none=dkind == L.DIST_NONE,
        hold=np.where(is_rand, P[:, L.HOLD], 1.0),
        table=(inputs.table, inputs.table_start, inputs.table_len - 1),
        ring=np.where(lane, radii[-1], rho),  # the metrics' ring: the last lane
        ex_on=ex_on,
        any_exit=bool(np.any(ex_on)),
        angle=P[:, L.EXIT_ANGLE],
        after=P[:, L.EXIT_AFTER],
        ramp=np.where(ex_on, P[:, L.EXIT_RAMP], 1.0),
    )


class _Exit(NamedTuple):
    """The ring exit's state per member (RingExit's, without x and y: those are sa and
    sb), and whether each member is on its exit path this period."""

    mode: Any
    th: Any
    arc: Any
    v: Any
    k0: Any
    clock: Any
    phi: Any
    exiting: Any


def _radius_at(b: _Members, ts: Any) -> tuple[FloatArray, FloatArray]:
    """``(rho(ts), d rho / dt)``: the lane schedule, or the constant radius."""
    if not b.any_lane:
        return b.rho, np.zeros(b.n)
    r, rate = lane_radius(ts, b.rho, b.lane_dur, b.starts, b.radii)
    return np.where(b.lane, r, b.rho), np.where(b.lane, rate, 0.0)


def _ring_signals(b: _Members, ts: Any, za: FloatArray, zb: FloatArray) -> tuple[FloatArray, ...]:
    """``(x_r, y_r, theta_r, v_r, omega_r)`` of the ring references at time ``ts``."""
    rho_t, rate = _radius_at(b, ts)
    vdp = vdp_signals(za, zb, b.cx, b.cy, b.mu, b.eps, rho_t, b.sgn)
    xr, yr, thr, vr, wr = (np.where(b.vdp, a, np.nan) for a in vdp)
    for where, kind, args in b.kinds:
        own = kind.signals(za, zb, b.cx, b.cy, b.rho, b.sgn, args)
        xr, yr, thr, vr, wr = (
            np.where(where, a, c) for a, c in zip(own, (xr, yr, thr, vr, wr), strict=True)
        )
    if b.any_lane:
        wl = lane_turn_rate(za - b.cx, zb - b.cy, b.mu, b.eps, rho_t, rate, b.sgn)
        wr = np.where(b.lane, wl, wr)
    if b.any_gov:
        lam = governor_scale(vr, wr, b.vmax, b.wmax)
        vr, wr = np.where(b.gov, lam * vr, vr), np.where(b.gov, lam * wr, wr)
    return xr, yr, thr, vr, wr


def _disturbance(b: _Members, ts: float) -> tuple[FloatArray, FloatArray]:
    """``(d1, d2)`` of every member at time ``ts``."""
    a1, a2, w1, w2, p1, p2 = b.dist
    table, tstart, tlast = b.table
    idx = hold_index(ts, b.hold, tlast).astype(np.int64) + tstart
    none = np.where(b.is_none, 0.0, np.nan)  # NaN: a code without a branch (refused before)
    d1 = np.where(b.is_sin, sinusoid(a1, w1, p1, ts), np.where(b.is_rand, table[idx, 0], none))
    d2 = np.where(b.is_sin, sinusoid(a2, w2, p2, ts), np.where(b.is_rand, table[idx, 1], none))
    return d1, d2


def _stage(
    b: _Members, ex: _Exit, z: tuple[Any, ...], u: tuple[Any, Any], ts: float
) -> tuple[Any, ...]:
    """Derivatives of ``(x, y, theta, sa, sb, exit heading, exit arc)`` at the stage
    argument ``z = (theta, sa, sb, exit heading, exit arc)`` with ``u = (v, omega)``."""
    zt, za, zb, ze, zarc = z
    cx, cy, mu, eps, sgn = b.cx, b.cy, b.mu, b.eps, b.sgn
    d1, d2 = _disturbance(b, ts)
    kx, ky, kt = unicycle_field(zt, u[0], u[1], d1, d2)
    rho_s, _ = _radius_at(b, ts)
    ka, kb = vdp_field(za - cx, zb - cy, mu, eps, rho_s, sgn)
    if b.any_gov:
        wr = np.where(b.wmax > 0.0, vdp_turn_rate(za - cx, zb - cy, mu, eps, b.rho, sgn), 1.0)
        lam = np.where(b.gov, governor_scale(hypot(ka, kb), wr, b.vmax, b.wmax), 1.0)
        ka, kb = np.where(b.gov, lam * ka, ka), np.where(b.gov, lam * kb, kb)
    ka, kb = np.where(b.vdp, ka, np.nan), np.where(b.vdp, kb, np.nan)
    for where, kind, args in b.kinds:
        ra, rb = kind.rate(za, zb, cx, cy, b.rho, sgn, args)
        ka, kb = np.where(where, ra, ka), np.where(where, rb, kb)
    if not b.any_exit:
        return kx, ky, kt, ka, kb, 0.0, 0.0
    fx, fy, fth, farc = exit_field(ze, zarc, ex.v, ex.k0, b.ramp)
    ka, kb = np.where(ex.exiting, fx, ka), np.where(ex.exiting, fy, kb)
    return kx, ky, kt, ka, kb, np.where(ex.exiting, fth, 0.0), np.where(ex.exiting, farc, 0.0)


def _sample(
    b: _Members, ex: _Exit, z: tuple[Any, ...], memory: tuple[Any, Any], t: float, dt: float
) -> tuple[Any, ...]:
    """Control sample at ``t`` of every member at ``z = (x, y, theta, sa, sb, ...)``:
    ``(x_r, y_r, e1, e2, e3, v, omega, drift, pred, exiting)``."""
    x, y, th, sa, sb = z[:5]
    xr, yr, thr, vr, wr = _ring_signals(b, t, sa, sb)
    exiting = ex.exiting
    if b.any_exit:
        exiting = b.ex_on & (ex.mode > 0.5)
        path = exit_signals(sa, sb, ex.th, ex.arc, ex.v, ex.k0, b.ramp)
        xr, yr, thr, vr, wr = (
            np.where(exiting, a, c) for a, c in zip(path, (xr, yr, thr, vr, wr), strict=True)
        )
    e1, e2, e3 = tracking_errors(x, y, th, xr, yr, thr)
    k1, k2, k3, ks, mode, phi = b.law
    v, om = sliding_mode_inputs(e1, e2, e3, vr, wr, k1, k2, k3, ks, mode, phi, dt)
    drift, pred = memory
    if b.any_obs:
        vo, _, d_new, p_new = observer_inputs(
            e1, e2, e3, vr, wr, k1, k2, k3, ks, b.gain, dt, drift, pred
        )
        v = np.where(b.obs, vo, v)
        drift, pred = np.where(b.obs, d_new, drift), np.where(b.obs, p_new, pred)
    if b.any_lim:
        vl, oml = limit_inputs(v, om, *b.lim)
        v, om = np.where(b.lim_on, vl, v), np.where(b.lim_on, oml, om)
    return xr, yr, e1, e2, e3, v, om, drift, pred, exiting


def _period(
    b: _Members, ex: _Exit, z: tuple[Any, ...], u: tuple[Any, Any], alive: Any, t: float,
    clock: tuple[float, int],
) -> tuple[tuple[Any, ...], _Exit]:  # fmt: skip
    """The control period from ``t`` (``clock = (h, sub)``) of every alive member:
    ``z = (x, y, theta, sa, sb, exit heading, exit arc)`` after it, and the exit state
    (RingExit.normalize: the switch to the exit path, heading wrapped)."""
    h, sub = clock
    e_clock = ex.clock
    for j in range(sub):
        tau = t + j * h
        t_mid, t_end = rk4_stage_times(tau, h)
        k_1 = _stage(b, ex, z[2:], u, tau)
        k_2 = _stage(b, ex, _move(rk4_half, z, k_1, h), u, t_mid)
        k_3 = _stage(b, ex, _move(rk4_half, z, k_2, h), u, t_mid)
        k_4 = _stage(b, ex, _move(rk4_full, z, k_3, h), u, t_end)
        # Stopped members keep the state they were stopped in.
        z = tuple(
            np.where(alive, rk4_combine(z[i], k_1[i], k_2[i], k_3[i], k_4[i], h), z[i])
            for i in range(7)
        )
        if b.any_exit:
            e_clock = rk4_combine(e_clock, 1.0, 1.0, 1.0, 1.0, h)
    x, y, th, sa, sb, e_th, e_arc = z
    th = np.where(alive, wrap(th), th)
    sa = np.where(alive & b.phase, wrap(sa), sa)
    ex = ex._replace(th=e_th, arc=e_arc, clock=e_clock)
    if b.any_exit:
        ex = _exit_switch(b, ex, sa, sb, alive)
    return (x, y, th, sa, sb, ex.th, ex.arc), ex


def _exit_switch(b: _Members, ex: _Exit, sa: Any, sb: Any, alive: Any) -> _Exit:
    """RingExit.normalize after a period: the switch to the exit path, heading wrapped."""
    polar = atan2(sb - b.cy, sa - b.cx)
    switch = alive & b.ex_on & (ex.mode < 0.5) & (ex.clock >= b.after)
    switch &= exit_crossed(ex.phi, polar, b.angle)
    e_th, e_v, e_k0, e_mode = ex.th, ex.v, ex.k0, ex.mode
    if np.any(switch):
        _, _, thr, vr, wr = _ring_signals(b, ex.clock, sa, sb)
        e_th, e_v = np.where(switch, thr, e_th), np.where(switch, vr, e_v)
        e_k0 = np.where(switch, wr / vr, e_k0)
        e_mode = np.where(switch, 1.0, e_mode)
    e_phi = np.where(alive, polar, ex.phi)
    e_th = np.where(alive, wrap(e_th), e_th)
    return ex._replace(mode=e_mode, th=e_th, v=e_v, k0=e_k0, phi=e_phi)


def _run(inputs: BatchInputs, radius: float) -> tuple[FloatArray, FloatArray]:
    cfg = inputs.config
    n, dt, sub = cfg.n_steps, cfg.dt, cfg.substeps
    b = _members(inputs)
    N = b.n
    x, y, th = (inputs.q0[:, i].copy() for i in range(3))
    sa, sb = inputs.s0[:, 0].copy(), inputs.s0[:, 1].copy()
    zeros = np.zeros(N)
    e_phi = np.where(b.ex_on, atan2(sb - b.cy, sa - b.cx), 0.0)
    ex = _Exit(zeros, zeros, zeros, zeros, zeros, zeros, e_phi, np.zeros(N, dtype=bool))
    z: tuple[Any, ...] = (x, y, th, sa, sb, zeros, zeros)
    memory = (np.zeros(N), np.full(N, np.nan))
    alive = inputs.valid.copy()
    state = metrics_init(np.zeros(N))
    mring = metrics_ring(b.cx, b.cy, b.ring)
    clock = metrics_clock(n, dt)
    for k in range(n + 1):
        t = k * dt
        xr, yr, e1, e2, e3, v, om, drift, pred, exiting = _sample(b, ex, z, memory, t, dt)
        memory = (drift, pred)
        ex = ex._replace(exiting=exiting)
        ok = healthy(z[0], z[1], z[2], v, om, xr, yr, radius, dt)
        state = metrics_update(state, alive, ok, k, (z[0], z[1], v, om, e1, e2, e3), mring, clock)
        alive = alive & ok
        if not np.any(alive) or k == n:
            break
        z, ex = _period(b, ex, z, (v, om), alive, t, (dt / sub, sub))
    row = finish_metrics(state, clock)
    M = np.stack(np.broadcast_arrays(*row), axis=-1).astype(np.float64)
    x, y, th, sa, sb = z[:5]
    F = np.stack((x, y, th, sa, np.where(b.phase, 0.0, sb)), axis=-1)
    invalid = ~inputs.valid
    M[invalid] = np.nan
    F[invalid] = 0.0
    return M, F
