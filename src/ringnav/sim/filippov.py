"""Event-driven simulation of the continuous-time closed loop in the sense of Filippov.

The state is the robot pose and the reference state, ``z = (x, y, theta, s_ref)``;
the law (26)-(27) is evaluated continuously (no sampling). The switching
surface ``e1 = 0`` (:class:`~ringnav.sim.surface.SlidingSurface`) splits the
state space into three modes:

``above`` / ``below``
    ``e1 > 0`` / ``e1 < 0``: ``sign(e1) = +1`` / ``-1`` and the closed loop is
    smooth. It is integrated by an adaptive Dormand-Prince 8(5,3) solver
    (:class:`scipy.integrate.DOP853`); after every accepted step the crossing
    witness ``e1`` is checked with its typed trigger rule and, when it fires,
    the hit time is found by Brent's method on the step's dense output.
``sliding``
    On the surface with ``|a| < ks`` (``a = e2 (omega + d2) - d1``) both
    one-sided fields point at it. The solution stays on it with the equivalent
    control ``sign(e1) = a / ks``. The reduced dynamics are integrated in
    surface coordinates ``w = (theta, e2, s_ref)``:
    ``theta' = omega + d2``, ``e2' = v_r sin(e3)``, ``s_ref' = f_ref``, and the
    robot position is rebuilt with ``e1 = 0`` exactly. Sliding ends when
    ``|a| / ks`` reaches 1, on the side ``a`` points to.

At each hit of the surface the mode that follows is decided from the two
one-sided fields (:meth:`SlidingSurface.classify`): a crossing, the start of
sliding, or (after sliding) the side the solution leaves to. This is the
event-driven scheme of Piiroinen and Kuznetsov (ACM TOMS 34(3), 2008),
reduced to a single surface whose normal component is affine in ``sign(e1)``.

Outputs are sampled on the grid ``k * dt`` from the dense output, so the
:class:`~ringnav.sim.Trajectory` has the same signals as the sampled engine;
``v`` is the continuous law at the sample (with ``a / ks`` while sliding).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.integrate import DOP853
from scipy.optimize import brentq

from ringnav.controllers.errors import E1, E3, body_frame_errors
from ringnav.controllers.law import SlidingModeController
from ringnav.controllers.sliding_mode import speed_law, turn_rate_law
from ringnav.core.errors import ConfigError
from ringnav.core.progress import Progress
from ringnav.plants.unicycle import THETA, X, Y, unicycle_rhs
from ringnav.references.base import FloatArray, ReferenceSignals
from ringnav.references.exit import RingExit
from ringnav.sim.loop import ClosedLoop, SimConfig
from ringnav.sim.surface import Mode, SlidingSurface, WitnessFunction, sign_of_mode
from ringnav.sim.trajectory import SIGNALS, STATUS_DIVERGED, STATUS_OK, Event, Trajectory

#: Event kinds recorded by :func:`simulate_filippov`.
EVENT_KINDS = ("cross", "enter_sliding", "leave_sliding")

Rhs = Callable[[float, FloatArray], FloatArray]


def continuous_rhs(loop: ClosedLoop, sign: Callable[[FloatArray], FloatArray]) -> Rhs:
    """Right-hand side of the continuous closed loop with a given map ``e -> sign value``.

    ``sign`` receives the errors (22) and returns the value used for ``sign(e1)``
    in (26): a constant +-1 in a regular mode, or ``numpy.sign(e[..., 0])`` for
    the plain discontinuous field that a general-purpose solver would be given.
    """
    ctrl = _law(loop)
    ref, dist, gains = loop.reference, loop.disturbance, ctrl.gains

    def rhs(t: float, z: FloatArray) -> FloatArray:
        sig = ref.signals(t, z[3:])
        e = body_frame_errors(z[:3], sig.x_r, sig.y_r, sig.theta_r)
        omega = turn_rate_law(e, sig.v_r, sig.omega_r, gains)
        v = speed_law(e, sig.v_r, sign(e), gains)
        u = np.stack((v, omega), axis=-1)
        return np.concatenate((unicycle_rhs(z[:3], u, dist(t)), ref.rhs(t, z[3:])))

    return rhs


def _law(loop: ClosedLoop) -> SlidingModeController:
    ctrl = loop.controller
    if not isinstance(ctrl, SlidingModeController):
        raise ConfigError(
            "sim.method",
            "'filippov' simulates the continuous law (26)-(27) of a SlidingModeController; "
            "a sampled-data law (e.g. with controller.observer_gain) needs 'sampled'",
        )
    if ctrl.sign != "explicit":
        raise ConfigError(
            "controller.sign",
            f"{ctrl.sign!r} is a sampled-data discretization of sign(e1); 'filippov' solves "
            "the continuous law with the set-valued sign: use controller.sign = 'explicit' "
            "(the paper's sign(e1)), or sim.method = 'sampled'",
        )
    if isinstance(loop.reference, RingExit):
        raise ConfigError(
            "maneuver.exit_angle",
            "the ring exit switches at control samples, which 'filippov' does not have; "
            "use sim.method = 'sampled'",
        )
    return ctrl


@dataclass(frozen=True, slots=True)
class _Segment:
    """A piece of solution in one mode: dense output on ``[t0, t1]`` (chart coords if sliding)."""

    mode: Mode
    t0: float
    t1: float
    sol: Callable[[FloatArray], FloatArray]


def simulate_filippov(
    loop: ClosedLoop,
    config: SimConfig,
    *,
    params: Mapping[str, Any] | None = None,
    progress: Progress | None = None,
    max_events: int = 100_000,
) -> Trajectory:
    """Filippov solution of the continuous closed loop (1)-(3), (14)-(15), (26)-(27).

    Parameters
    ----------
    loop : ClosedLoop
        A single run (no batch axes) with a :class:`SlidingModeController`
        and no input limits; ``controller.sign`` must be ``explicit`` (here the
        set-valued sign), and the reference no :class:`RingExit`.
    config : SimConfig
        ``t_final``, the output grid ``dt``, and the solver tolerances ``rtol``,
        ``atol`` (required).
    params : mapping, optional
        Flattened scenario stored in the result.
    progress : callable, optional
        ``progress(done, total)`` in output samples.
    max_events : int
        Safety cap on surface events; the run stops with a message beyond it.

    Returns
    -------
    Trajectory
        Signals on ``k * dt``; ``events`` holds every crossing, entry into and
        exit from sliding, in time order.
    """
    ctrl = _checked_law(loop, config)
    surface = SlidingSurface(
        reference=loop.reference, gains=ctrl.gains, disturbance=loop.disturbance
    )
    t_end = config.n_steps * config.dt
    z = np.concatenate((loop.q0, loop.reference.normalize(loop.s0.copy())))
    e0 = surface.value(0.0, z)
    mode: Mode = "above" if e0 > 0 else "below" if e0 < 0 else _classify(surface, 0.0, z)
    t = 0.0
    y = surface.chart(t, z) if mode == "sliding" else z
    segments: list[_Segment] = []
    events: list[Event] = [Event(t=0.0, kind="enter_sliding")] if mode == "sliding" else []
    n = config.n_steps

    def tick(t_now: float) -> None:
        if progress is not None:
            progress(min(int(t_now / config.dt), n), n)

    message = "completed"
    status = STATUS_OK
    if not _healthy(z, config.divergence_radius):
        t_end = t  # nothing to integrate: report the start as the divergence point
        status = STATUS_DIVERGED
        message = f"diverged (non-finite state or beyond {config.divergence_radius:g} m) at t = 0 s"
    while t < t_end:
        fun, witness = _mode_system(loop, surface, mode)
        seg, y_end, hit, bad = _integrate(fun, witness, t, y, t_end, config, mode, surface, tick)
        segments.append(seg)
        t = seg.t1
        if bad:
            status = STATUS_DIVERGED
            radius = config.divergence_radius
            message = f"diverged (non-finite state or beyond {radius:g} m) at t = {t:g} s"
            break
        if not hit:
            break
        if len(events) >= max_events:
            status = STATUS_DIVERGED
            message = f"stopped after {max_events} surface events at t = {t:g} s"
            break
        mode, y, event = _switch(surface, mode, t, y_end)
        if event is not None:
            events.append(event)
    if progress is not None:
        progress(config.n_steps, config.n_steps)
    signals = _sample(loop, ctrl, surface, segments, config)
    return Trajectory(
        signals=signals,
        status=status,
        message=message,
        params=dict(params or {}),
        events=tuple(events),
    )


def _checked_law(loop: ClosedLoop, config: SimConfig) -> SlidingModeController:
    """The loop's sliding-mode law, refused where the Filippov solution is not modelled."""
    ctrl = _law(loop)
    if loop.q0.ndim != 1:
        raise ConfigError("sim.method", "'filippov' runs one initial state at a time (no batch)")
    if loop.limits is not None:
        raise ConfigError("sim.method", "'filippov' does not model input limits; use 'sampled'")
    if config.rtol is None or config.atol is None:
        raise ConfigError("sim.rtol", "must be set (> 0) when sim.method = 'filippov'")
    return ctrl


def _switch(
    surface: SlidingSurface, mode: Mode, t: float, y_end: FloatArray
) -> tuple[Mode, FloatArray, Event | None]:
    """The mode after a surface event at ``t``, the state to go on from (chart
    coordinates when sliding) and the event recorded (None for a grazing touch)."""
    if mode == "sliding":
        z_ev = surface.lift(t, y_end)
        e, sig = surface.errors(t, z_ev)
        a, _ = surface.drift(t, e, sig)
        return ("above" if float(a) > 0 else "below"), z_ev, Event(t=t, kind="leave_sliding")
    new = _classify(surface, t, y_end)
    if new == "sliding":
        return new, surface.chart(t, y_end), Event(t=t, kind="enter_sliding")
    # a grazing touch (new == mode) is not an event
    return new, y_end, (Event(t=t, kind="cross") if new != mode else None)


def sliding_intervals(traj: Trajectory) -> list[tuple[float, float]]:
    """The ``[enter, leave]`` time intervals of sliding recorded in ``traj.events``.

    An interval still open at the end of the run closes at the last sample.
    """
    out: list[tuple[float, float]] = []
    start: float | None = None
    for ev in traj.events:
        if ev.kind == "enter_sliding":
            start = ev.t
        elif ev.kind == "leave_sliding" and start is not None:
            out.append((start, ev.t))
            start = None
    if start is not None:
        out.append((start, float(traj.t[-1])))
    return out


def _classify(surface: SlidingSurface, t: float, z: FloatArray) -> Mode:
    e, sig = surface.errors(t, z)
    a, _ = surface.drift(t, e, sig)
    return surface.classify(float(a))


def _mode_system(
    loop: ClosedLoop, surface: SlidingSurface, mode: Mode
) -> tuple[Rhs, WitnessFunction]:
    if mode != "sliding":
        value = sign_of_mode(mode)
        return continuous_rhs(loop, lambda e: np.full(e.shape[:-1], value)), surface.crossing(mode)
    ref = loop.reference

    def reduced(t: float, w: FloatArray) -> FloatArray:
        z = surface.lift(t, w)
        e, sig = surface.errors(t, z)
        e[..., E1] = 0.0
        _, omega = surface.drift(t, e, sig)
        d2 = loop.disturbance(t)[..., 1]
        return np.concatenate(([omega + d2], [sig.v_r * np.sin(e[..., E3])], ref.rhs(t, w[2:])))

    return reduced, surface.exit_witness()


def _integrate(
    fun: Rhs,
    witness: WitnessFunction,
    t0: float,
    y0: FloatArray,
    t_end: float,
    config: SimConfig,
    mode: Mode,
    surface: SlidingSurface,
    tick: Callable[[float], None],
) -> tuple[_Segment, FloatArray, bool, bool]:
    """Integrate one mode until its witness fires, ``t_end``, or divergence."""
    assert config.rtol is not None
    assert config.atol is not None
    solver = DOP853(fun, t0, y0, t_end, rtol=config.rtol, atol=config.atol)
    pieces: list[tuple[float, float, Any]] = []
    w_old = witness(t0, y0)
    hit = bad = False
    t1, y1 = t0, y0
    while solver.status == "running":
        solver.step()
        if solver.status == "failed":
            bad = True
            break
        dense = solver.dense_output()
        ta, tb = float(solver.t_old), float(solver.t)
        y_new = solver.y
        w_new = witness(tb, y_new)
        if witness.triggered(w_old, w_new):
            tc = brentq(lambda s, f=dense: witness(s, f(s)), ta, tb, xtol=1e-15, rtol=8.9e-16)
            pieces.append((ta, tc, dense))
            t1, y1, hit = tc, dense(tc), True
            break
        pieces.append((ta, tb, dense))
        t1, y1, w_old = tb, y_new, w_new
        tick(tb)
        z_new = surface.lift(tb, y_new) if mode == "sliding" else y_new
        if not _healthy(z_new, config.divergence_radius):
            bad = True
            break
    return _Segment(mode=mode, t0=t0, t1=t1, sol=_join(pieces, y0)), np.asarray(y1), hit, bad


def _join(
    pieces: list[tuple[float, float, Any]], y0: FloatArray
) -> Callable[[FloatArray], FloatArray]:
    """One dense output ``t -> (len(t), n)`` over consecutive step interpolants."""
    ends = np.array([p[1] for p in pieces])

    def sol(ts: FloatArray) -> FloatArray:
        out = np.empty((ts.size, y0.size))
        if not pieces:
            out[:] = y0
            return out
        idx = np.minimum(np.searchsorted(ends, ts, side="left"), len(pieces) - 1)
        for i in np.unique(idx):
            sel = idx == i
            out[sel] = np.asarray(pieces[i][2](ts[sel])).T
        return out

    return sol


def _healthy(z: FloatArray, radius: float) -> bool:
    return bool(np.all(np.isfinite(z)) and np.hypot(z[X], z[Y]) < radius)


def _sample(
    loop: ClosedLoop,
    ctrl: SlidingModeController,
    surface: SlidingSurface,
    segments: list[_Segment],
    config: SimConfig,
) -> dict[str, FloatArray]:
    """Every signal of :data:`SIGNALS` on the grid ``k * dt`` (NaN after a stop)."""
    n = config.n_steps
    grid: FloatArray = np.arange(n + 1, dtype=np.float64) * config.dt
    nz = loop.q0.size + loop.s0.size
    z = np.full((n + 1, nz), np.nan)
    sigma = np.full(n + 1, np.nan)
    sliding = np.zeros(n + 1, dtype=bool)
    done = 0
    for seg in segments:
        hi = int(np.searchsorted(grid, seg.t1, side="right"))
        if hi <= done:
            continue
        ts = grid[done:hi]
        ys = seg.sol(ts)
        if seg.mode == "sliding":
            ys = surface.lift(ts, ys)
            sliding[done:hi] = True
        else:
            sigma[done:hi] = sign_of_mode(seg.mode)
        z[done:hi] = ys
        done = hi
    ref, gains = loop.reference, ctrl.gains
    sig = ref.signals(grid, z[:, 3:])
    e = body_frame_errors(z[:, :3], sig.x_r, sig.y_r, sig.theta_r)
    omega = turn_rate_law(e, sig.v_r, sig.omega_r, gains)
    d = loop.disturbance(grid)
    if np.any(sliding):
        e_s = e[sliding].copy()
        e_s[:, E1] = 0.0
        sub = ReferenceSignals(
            *(np.asarray(f)[sliding] for f in (sig.x_r, sig.y_r, sig.theta_r, sig.v_r, sig.omega_r))
        )
        a, _ = surface.drift(grid[sliding], e_s, sub)
        sigma[sliding] = a / gains.ks
    v = speed_law(e, sig.v_r, sigma, gains)
    theta_r = np.unwrap(sig.theta_r)
    out = {
        "t": grid,
        "x": z[:, X],
        "y": z[:, Y],
        "theta": z[:, THETA],
        "x_r": sig.x_r,
        "y_r": sig.y_r,
        "theta_r": theta_r,
        "v_r": sig.v_r,
        "omega_r": sig.omega_r,
        "e1": e[:, 0],
        "e2": e[:, 1],
        "e3": e[:, 2],
        "v": v,
        "omega": omega,
        "d1": d[:, 0],
        "d2": d[:, 1],
        "V": ctrl.lyapunov(e),
    }
    return {k: np.asarray(out[k], dtype=np.float64) for k in SIGNALS}
