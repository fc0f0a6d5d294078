"""Sampled-data closed-loop simulation: controller at period dt with a zero-order hold.

At each sample ``t_k = k dt`` the controller reads the robot pose and the
reference, computes (22) and (26)-(27), and holds ``(v, omega)`` until
``t_{k+1}`` (the timing of Drake's ``ZeroOrderHold`` and of a fixed-step
Simulink model). Between samples the robot (1)-(3) and the reference generator
are integrated together with classical RK4 steps of at most ``max_step``, the
disturbance being evaluated at every stage.

Angles never accumulate: the robot heading and the circle's phase are wrapped
after every period and made continuous for output by counting whole turns, so
hours-long runs keep full precision. Times are ``k * dt`` from the integer
sample index, never a running sum.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from ringnav.controllers.errors import E1, E2, E3, body_frame_errors
from ringnav.core.angles import nearest_turn, wrap
from ringnav.core.errors import ConfigError
from ringnav.core.fastmath import ARGUMENT_BOUND
from ringnav.core.progress import Progress
from ringnav.plants.unicycle import THETA, X, Y, unicycle_rhs
from ringnav.references.base import FloatArray
from ringnav.sim.loop import ClosedLoop, SimConfig
from ringnav.sim.rk4 import rk4_step
from ringnav.sim.trajectory import SIGNALS, STATUS_DIVERGED, STATUS_OK, Trajectory


def simulate_numpy(
    loop: ClosedLoop,
    config: SimConfig,
    *,
    params: Mapping[str, Any] | None = None,
    progress: Progress | None = None,
) -> Trajectory:
    """Run the sampled-data closed loop on the numpy engine.

    ``loop.q0`` and ``loop.s0`` may carry leading batch axes; every member is
    simulated with the same reference, controller and disturbance (the batch
    engine of :mod:`ringnav.batch` varies those too). Which engine runs a loop
    (this one or the single-run kernel) is chosen by
    :func:`ringnav.dispatch.simulate`, above both.

    Parameters
    ----------
    loop : ClosedLoop
        What to simulate.
    config : SimConfig
        Duration, control period and integrator step; ``config.record_every``
        must be 1 (only the kernel decimates).
    params : mapping, optional
        Flattened scenario stored in the result for replay.
    progress : callable, optional
        Called as ``progress(done, total)`` about a hundred times along the run.

    Returns
    -------
    Trajectory
    """
    if config.record_every != 1:
        raise ConfigError(
            "sim.record_every",
            f"{config.record_every}: the numpy engine records every sample; only the "
            "single-run kernel decimates",
        )
    with np.errstate(all="ignore"):  # a diverging run overflows before _healthy stops it
        return _numpy_engine(loop, config, params, progress)


def _numpy_engine(
    loop: ClosedLoop,
    config: SimConfig,
    params: Mapping[str, Any] | None,
    progress: Progress | None,
) -> Trajectory:
    """The numpy engine of :func:`simulate_numpy`: any loop, batch axes included."""
    ref, ctrl, dist = loop.reference, loop.controller, loop.disturbance
    # The law's state (None for a memoryless law) travels from sample to sample.
    cstate = ctrl.init(loop.q0.shape[:-1])
    n, dt = config.n_steps, config.dt
    h = dt / config.substeps
    q = loop.q0.copy()
    s = ref.normalize(loop.s0.copy())
    batch = q.shape[:-1]
    out = {name: np.full((*batch, n + 1), np.nan) for name in SIGNALS}
    out["t"] = np.arange(n + 1) * dt
    theta_prev = q[..., THETA].copy()
    theta_r_prev: FloatArray | None = None
    alive = np.ones(batch, dtype=bool)
    diverged_at = np.full(batch, np.nan)
    report_every = max(1, n // 100)

    for k in range(n + 1):
        t = k * dt
        sig = ref.signals(t, s)
        e = body_frame_errors(q, sig.x_r, sig.y_r, sig.theta_r)
        u, cstate = ctrl.step(q, e, sig, dt, cstate)
        if loop.limits is not None:
            u = loop.limits.apply(u)
        d = dist(t)
        theta_c = nearest_turn(q[..., THETA], theta_prev)
        theta_r_c = sig.theta_r if theta_r_prev is None else nearest_turn(sig.theta_r, theta_r_prev)
        theta_prev, theta_r_prev = theta_c, theta_r_c
        _record(out, k, {
            "x": q[..., X], "y": q[..., Y], "theta": theta_c, "x_r": sig.x_r, "y_r": sig.y_r,
            "theta_r": theta_r_c, "v_r": sig.v_r, "omega_r": sig.omega_r, "e1": e[..., E1],
            "e2": e[..., E2], "e3": e[..., E3], "v": u[..., 0], "omega": u[..., 1],
            "d1": d[..., 0], "d2": d[..., 1], "V": ctrl.lyapunov(e),
        })  # fmt: skip

        bad = alive & ~_healthy(q, sig.x_r, sig.y_r, u, config.divergence_radius, dt)
        if np.any(bad):
            diverged_at[bad] = t
            alive &= ~bad
            q = np.where(alive[..., None], q, np.nan)
            for name in SIGNALS[1:]:
                out[name][..., k][bad] = np.nan
            if not np.any(alive):
                break
        if k == n:
            break
        q, s = _period(loop, q, s, u, t, config.substeps, h)
        if progress is not None and (k % report_every == 0):
            progress(k, n)

    if progress is not None:
        progress(n, n)
    status_arr = np.where(np.isnan(diverged_at), STATUS_OK, STATUS_DIVERGED)
    status: object = str(status_arr) if status_arr.ndim == 0 else status_arr
    message = _status_message(diverged_at, config.divergence_radius)
    return Trajectory(signals=out, status=status, message=message, params=dict(params or {}))


def _record(out: Mapping[str, FloatArray], k: int, row: Mapping[str, Any]) -> None:
    """Sample ``k`` of each signal of ``row`` into its series in ``out``."""
    for name, value in row.items():
        out[name][..., k] = value


def _period(
    loop: ClosedLoop, q: FloatArray, s: FloatArray, u: FloatArray, t: float, substeps: int,
    h: float,
) -> tuple[FloatArray, FloatArray]:  # fmt: skip
    """The control period from ``t``: ``substeps`` RK4 steps of ``h`` of the unicycle and
    the reference with ``u`` held; the next pose (heading wrapped) and reference state."""
    ref, dist, nq = loop.reference, loop.disturbance, q.shape[-1]

    def rhs(tau: float, z: FloatArray) -> FloatArray:
        return np.concatenate(
            (unicycle_rhs(z[..., :nq], u, dist(tau)), ref.rhs(tau, z[..., nq:])), axis=-1
        )

    z = np.concatenate((q, s), axis=-1)
    for j in range(substeps):
        z = rk4_step(rhs, t + j * h, z, h)
    q = z[..., :nq].copy()
    q[..., THETA] = wrap(q[..., THETA])
    return q, ref.normalize(z[..., nq:])


def _healthy(
    q: FloatArray, x_r: FloatArray, y_r: FloatArray, u: FloatArray, radius: float, dt: float
) -> np.ndarray:
    """As :func:`ringnav.batch.closed_loop.healthy`: finite, inside ``radius``, and
    ``|v|`` and ``|theta| + dt |omega|`` below :data:`~ringnav.core.fastmath.ARGUMENT_BOUND`
    (the contract every backend shares; numpy's own sin/cos would be valid beyond it)."""
    finite = np.all(np.isfinite(q), axis=-1) & np.all(np.isfinite(u), axis=-1)
    finite &= np.isfinite(x_r) & np.isfinite(y_r)
    with np.errstate(invalid="ignore"):
        inside = (np.hypot(q[..., X], q[..., Y]) < radius) & (np.hypot(x_r, y_r) < radius)
        valid = np.abs(q[..., THETA]) + dt * np.abs(u[..., 1]) < ARGUMENT_BOUND
        valid &= np.abs(u[..., 0]) < ARGUMENT_BOUND
    return np.asarray(finite & inside & valid)


def _status_message(diverged_at: FloatArray, radius: float) -> str:
    if np.all(np.isnan(diverged_at)):
        return "completed"
    first = float(np.nanmin(diverged_at))
    count = int(np.sum(~np.isnan(diverged_at)))
    return (
        f"{count} run(s) diverged (non-finite state, beyond {radius:g} m, "
        "or heading out of sin/cos range); "
        f"first at t = {first:g} s"
    )
