"""The batch kernel in numpy: members on the leading axis, the time loop in Python.

It calls the same model formulas as :func:`ringnav.batch.scalar.run_member`
(references, errors (22), law (26)-(27), unicycle (1)-(3), the RK4 tableau,
the streamed metrics), on arrays with one value per member, so both kernels
(and the single-run engine) agree to rounding. Members of different kinds
(VdP or circle, sign mode, disturbance) are evaluated side by side and selected
with ``numpy.where``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ringnav.batch import layout as L
from ringnav.batch.closed_loop import healthy
from ringnav.batch.pack import BatchInputs
from ringnav.controllers.base import limit_inputs
from ringnav.controllers.errors import tracking_errors
from ringnav.controllers.law import sliding_mode_inputs
from ringnav.controllers.observer import observer_inputs
from ringnav.core.elementary import atan2, hypot, sin, wrap
from ringnav.metrics import RING_TOLERANCE, TRANSIENT_WINDOW
from ringnav.metrics.stream import finish_metrics, neumaier, peaks, ring_error, unwrap_correction
from ringnav.plants.disturbances import hold_index, sinusoid
from ringnav.plants.unicycle import unicycle_field
from ringnav.references.base import FloatArray
from ringnav.references.circle import circle_rate, circle_signals
from ringnav.references.exit import exit_crossed, exit_field, exit_signals
from ringnav.references.governor import governor_scale
from ringnav.references.lanes import lane_radius, lane_turn_rate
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


def _run(inputs: BatchInputs, radius: float) -> tuple[FloatArray, FloatArray]:
    cfg = inputs.config
    n, dt, sub = cfg.n_steps, cfg.dt, cfg.substeps
    P = inputs.params
    N = P.shape[0]
    vdp = P[:, L.REF_KIND] != L.REF_CIRCLE
    gov = P[:, L.REF_KIND] == L.REF_GOVERNED
    any_gov = bool(np.any(gov))
    vmax, wmax = P[:, L.VMAX], P[:, L.WMAX]
    mu, eps, rho = P[:, L.MU], P[:, L.EPS], P[:, L.RHO]
    lane = P[:, L.REF_KIND] == L.REF_LANES
    any_lane = bool(np.any(lane))
    lane_dur = np.where(lane, P[:, L.LANE_DUR], 1.0)
    starts = tuple(P[:, L.LANE_T + i] for i in range(L.MAX_LANES))
    radii = tuple(np.where(lane, P[:, L.LANE_R + i], rho) for i in range(L.MAX_LANES))
    cx, cy, sgn = P[:, L.CX], P[:, L.CY], P[:, L.DSIGN]
    k1, k2, k3, ks, phi = P[:, L.K1], P[:, L.K2], P[:, L.K3], P[:, L.KS], P[:, L.PHI]
    mode = P[:, L.SIGN_MODE]
    obs = mode == L.SIGN_OBSERVER
    any_obs = bool(np.any(obs))
    gain = P[:, L.OBS]
    lim = tuple(P[:, c] for c in (L.LIM_V, L.LIM_W, L.LIM_WHEEL, L.LIM_HALF, L.LIM_RADIUS))
    lim_on = (lim[0] > 0) | (lim[1] > 0) | (lim[2] > 0)
    any_lim = bool(np.any(lim_on))
    lim = (*lim[:4], np.where(lim_on, lim[4], 1.0))
    drift, pred = np.zeros(N), np.full(N, np.nan)
    dkind = P[:, L.DIST_KIND]
    a1, a2, w1, w2 = P[:, L.A1], P[:, L.A2], P[:, L.W1], P[:, L.W2]
    p1, p2 = P[:, L.P1], P[:, L.P2]
    is_sin = dkind == L.DIST_SINUSOID
    is_rand = dkind == L.DIST_RANDOM
    hold = np.where(is_rand, P[:, L.HOLD], 1.0)
    tstart, tlast = inputs.table_start, inputs.table_len - 1
    table = inputs.table
    h = dt / sub
    ring = np.where(lane, radii[-1], rho)  # the metrics' ring: the last lane
    # The ring exit: its parameters and state (RingExit's, without x and y: sa and sb).
    ex_on = P[:, L.EXIT_ON] > 0.5
    any_exit = bool(np.any(ex_on))
    angle, after = P[:, L.EXIT_ANGLE], P[:, L.EXIT_AFTER]
    ramp = np.where(ex_on, P[:, L.EXIT_RAMP], 1.0)
    e_mode, e_th, e_arc, e_v, e_k0, e_clock = (np.zeros(N) for _ in range(6))
    exiting = np.zeros(N, dtype=bool)
    tol = RING_TOLERANCE * ring

    def radius_at(ts: float) -> tuple[FloatArray, FloatArray]:
        """``(rho(ts), d rho / dt)``: the lane schedule, or the constant radius."""
        if not any_lane:
            return rho, np.zeros(N)
        r, rate = lane_radius(ts, rho, lane_dur, starts, radii)
        return np.where(lane, r, rho), np.where(lane, rate, 0.0)

    x, y, th = (inputs.q0[:, i].copy() for i in range(3))
    sa, sb = inputs.s0[:, 0].copy(), inputs.s0[:, 1].copy()
    e_phi = np.where(ex_on, atan2(sb - cy, sa - cx), 0.0)
    alive = inputs.valid.copy()
    pk = tuple(np.full(N, -np.inf) for _ in range(6))
    ult_e1, ult_s3 = np.full(N, -np.inf), np.full(N, -np.inf)
    half = n // 2
    iae_pos, c_pos, iae_e3, c_e3 = (np.zeros(N) for _ in range(4))
    last_out = np.full(N, -1, dtype=np.int64)
    n_samples = n + 1
    tail = n_samples - max(2, n_samples // 10)
    ang_first, ang_prev, corr = np.zeros(N), np.zeros(N), np.zeros(N)
    died_at = np.full(N, np.nan)
    final: tuple[Any, ...] = tuple(np.full(N, np.nan) for _ in range(4))

    def ring_signals(ts: Any, za: FloatArray, zb: FloatArray) -> tuple[FloatArray, ...]:
        """``(x_r, y_r, theta_r, v_r, omega_r)`` of the ring references at time ``ts``."""
        rho_t, rate = radius_at(ts)
        ref = zip(
            vdp_signals(za, zb, cx, cy, mu, eps, rho_t, sgn),
            circle_signals(za, cx, cy, rho, mu, sgn),
            strict=True,
        )
        xr, yr, thr, vr, wr = (np.where(vdp, a, b) for a, b in ref)
        if any_lane:
            wl = lane_turn_rate(za - cx, zb - cy, mu, eps, rho_t, rate, sgn)
            wr = np.where(lane, wl, wr)
        if any_gov:
            lam = governor_scale(vr, wr, vmax, wmax)
            vr, wr = np.where(gov, lam * vr, vr), np.where(gov, lam * wr, wr)
        return xr, yr, thr, vr, wr

    def stage(
        zt: FloatArray, za: FloatArray, zb: FloatArray, ze: FloatArray, zarc: FloatArray,
        v: FloatArray, om: FloatArray, ts: float,
    ) -> tuple[Any, ...]:  # fmt: skip
        d1, d2 = disturbance(ts)
        kx, ky, kt = unicycle_field(zt, v, om, d1, d2)
        rho_s, _ = radius_at(ts)
        ka, kb = vdp_field(za - cx, zb - cy, mu, eps, rho_s, sgn)
        if any_gov:
            wr = np.where(wmax > 0.0, vdp_turn_rate(za - cx, zb - cy, mu, eps, rho, sgn), 1.0)
            lam = np.where(gov, governor_scale(hypot(ka, kb), wr, vmax, wmax), 1.0)
            ka, kb = np.where(gov, lam * ka, ka), np.where(gov, lam * kb, kb)
        ka, kb = np.where(vdp, ka, circle_rate(mu, sgn)), np.where(vdp, kb, 0.0)
        if not any_exit:
            return kx, ky, kt, ka, kb, 0.0, 0.0
        fx, fy, fth, farc = exit_field(ze, zarc, e_v, e_k0, ramp)
        ka, kb = np.where(exiting, fx, ka), np.where(exiting, fy, kb)
        return kx, ky, kt, ka, kb, np.where(exiting, fth, 0.0), np.where(exiting, farc, 0.0)

    def disturbance(ts: float) -> tuple[FloatArray, FloatArray]:
        idx = hold_index(ts, hold, tlast).astype(np.int64) + tstart
        d1 = np.where(is_sin, sinusoid(a1, w1, p1, ts), np.where(is_rand, table[idx, 0], 0.0))
        d2 = np.where(is_sin, sinusoid(a2, w2, p2, ts), np.where(is_rand, table[idx, 1], 0.0))
        return d1, d2

    for k in range(n + 1):
        t = k * dt
        xr, yr, thr, vr, wr = ring_signals(t, sa, sb)
        if any_exit:
            exiting = ex_on & (e_mode > 0.5)
            path = exit_signals(sa, sb, e_th, e_arc, e_v, e_k0, ramp)
            xr, yr, thr, vr, wr = (
                np.where(exiting, a, b) for a, b in zip(path, (xr, yr, thr, vr, wr), strict=True)
            )
        e1, e2, e3 = tracking_errors(x, y, th, xr, yr, thr)
        v, om = sliding_mode_inputs(e1, e2, e3, vr, wr, k1, k2, k3, ks, mode, phi, dt)
        if any_obs:
            vo, _, d_new, p_new = observer_inputs(
                e1, e2, e3, vr, wr, k1, k2, k3, ks, gain, dt, drift, pred
            )
            v = np.where(obs, vo, v)
            drift, pred = np.where(obs, d_new, drift), np.where(obs, p_new, pred)
        if any_lim:
            vl, oml = limit_inputs(v, om, *lim)
            v, om = np.where(lim_on, vl, v), np.where(lim_on, oml, om)

        bad = alive & ~healthy(x, y, th, v, om, xr, yr, radius, dt)
        if np.any(bad):
            died_at[bad] = t
            last_out[bad] = n
            alive &= ~bad
        if not np.any(alive):
            break
        ae1, ae2, ae3 = np.abs(e1), np.abs(e2), np.abs(e3)
        new = peaks(pk[0], pk[1], pk[2], pk[3], pk[4], pk[5], v, om, ae1, ae2, ae3)
        pk = tuple(np.where(alive, a, b) for a, b in zip(new, pk, strict=True))
        if k >= half:
            ult_e1 = np.where(alive, np.maximum(ult_e1, ae1), ult_e1)
            ult_s3 = np.where(alive, np.maximum(ult_s3, np.abs(sin(e3))), ult_s3)
        if t < TRANSIENT_WINDOW:
            tot, comp = neumaier(iae_pos, c_pos, ae1 + ae2)
            iae_pos, c_pos = np.where(alive, tot, iae_pos), np.where(alive, comp, c_pos)
            tot, comp = neumaier(iae_e3, c_e3, ae3)
            iae_e3, c_e3 = np.where(alive, tot, iae_e3), np.where(alive, comp, c_e3)
        rerr = ring_error(x, y, cx, cy, ring)
        last_out = np.where(alive & ~(rerr < tol), k, last_out)
        if k >= tail:
            ang = atan2(y - cy, x - cx)
            if k == tail:
                ang_first = np.where(alive, ang, ang_first)
            else:
                corr = np.where(alive, unwrap_correction(ang, ang_prev, corr), corr)
            ang_prev = np.where(alive, ang, ang_prev)
        if k == n:
            final = tuple(np.where(alive, a, np.nan) for a in (ae1, ae2, ae3, rerr))
            break
        for j in range(sub):
            tau = t + j * h
            t_mid, t_end = rk4_stage_times(tau, h)
            z = (x, y, th, sa, sb, e_th, e_arc)
            k_1 = stage(th, sa, sb, e_th, e_arc, v, om, tau)
            k_2 = stage(*_move(rk4_half, z, k_1, h), v, om, t_mid)
            k_3 = stage(*_move(rk4_half, z, k_2, h), v, om, t_mid)
            k_4 = stage(*_move(rk4_full, z, k_3, h), v, om, t_end)
            # Stopped members keep the state they were stopped in.
            x, y, th, sa, sb, e_th, e_arc = (
                np.where(alive, rk4_combine(z[i], k_1[i], k_2[i], k_3[i], k_4[i], h), z[i])
                for i in range(7)
            )
            if any_exit:
                e_clock = rk4_combine(e_clock, 1.0, 1.0, 1.0, 1.0, h)
        th = np.where(alive, wrap(th), th)
        sa = np.where(alive & ~vdp, wrap(sa), sa)
        if any_exit:  # RingExit.normalize: the switch to the exit path, heading wrapped
            polar = atan2(sb - cy, sa - cx)
            switch = alive & ex_on & (e_mode < 0.5) & (e_clock >= after)
            switch &= exit_crossed(e_phi, polar, angle)
            if np.any(switch):
                _, _, thr, vr, wr = ring_signals(e_clock, sa, sb)
                e_th, e_v = np.where(switch, thr, e_th), np.where(switch, vr, e_v)
                e_k0 = np.where(switch, wr / vr, e_k0)
                e_mode = np.where(switch, 1.0, e_mode)
            e_phi = np.where(alive, polar, e_phi)
            e_th = np.where(alive, wrap(e_th), e_th)

    swept = (ang_prev + corr) - ang_first
    iae = (iae_pos, c_pos, iae_e3, c_e3)
    row = finish_metrics(pk, (ult_e1, ult_s3), iae, final, last_out, swept, died_at, n, dt)  # type: ignore[arg-type]
    M = np.stack(np.broadcast_arrays(*row), axis=-1).astype(np.float64)
    F = np.stack((x, y, th, sa, np.where(vdp, sb, 0.0)), axis=-1)
    invalid = ~inputs.valid
    M[invalid] = np.nan
    F[invalid] = 0.0
    return M, F
