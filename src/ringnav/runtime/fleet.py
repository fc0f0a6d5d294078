"""The runtime of a fleet of robot replicas: each robot's own sensors, estimator and 50 Hz loop.

N simulated robots (:class:`~ringnav.plants.simulated.SimulatedRobot`) share one
physics world (:class:`~ringnav.plants.mujoco_world.MujocoWorld`): the world is
stepped once for all of them (:func:`~ringnav.plants.simulated.step_together`)
and each robot samples its own encoders and gyro, with its own noise stream.
Every control period ``dt`` (the single robot's loop, :mod:`ringnav.runtime.loop`):

1. every robot reads the samples that arrived and folds them into **its own**
   odometry + gyro estimate (:mod:`ringnav.estimation.odometry`), from the gyro
   bias it calibrated at rest;
2. the fleet's coordination (:func:`~ringnav.fleet.coordinate.coordinate`: phase
   consensus and join, the re-timed references, the law, the robots' input
   limits and the CBF filter) is computed from the robots' **estimated** poses,
   as the robots would exchange them;
3. each robot's command goes through its watchdog (a stale estimate commands
   zero) and the diff_drive limits, is converted to wheel speeds and sent;
4. the N references advance by one period (RK4 steps of at most
   ``runtime.reference_step``, the consensus held over the period).

The record is the fleet engine's (:data:`~ringnav.fleet.simulate.FLEET_SIGNALS`,
with the **true** pose from the physics and the true errors) plus the single
runtime's signals (:data:`~ringnav.runtime.loop.RUNTIME_SIGNALS`: the estimate,
the errors the law saw, wheels, watchdog) and ``robots_touched``, the number of
other robots a robot was in physical contact with during the period. ``v`` and
``omega`` are the commands sent (after the watchdog and the diff_drive limits);
``v_nom`` and ``omega_nom`` add back what the safety filter took off, so that
``v_nom - v`` is the filter's cut as in the fleet engine.
"""

from __future__ import annotations

import dataclasses
import logging
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from ringnav.controllers.errors import E1, E2, E3, body_frame_errors
from ringnav.core.angles import nearest_turn, wrap
from ringnav.estimation.odometry import OdometryParams, apply_batch, init_estimate
from ringnav.fleet.coordinate import Coordinated, coordinate, start_joins
from ringnav.fleet.model import Fleet, Slots
from ringnav.fleet.simulate import FLEET_SIGNALS, FleetTrajectory, fleet_record
from ringnav.plants.simulated import SimulatedRobot, step_together
from ringnav.references.base import FloatArray
from ringnav.runtime.limits import wheel_speeds
from ringnav.runtime.loop import RUNTIME_SIGNALS, RuntimeConfig, gyro_bias
from ringnav.sensors.encoders import EncoderParams
from ringnav.sim.rk4 import rk4_step
from ringnav.sim.trajectory import SIGNALS, STATUS_DIVERGED, STATUS_OK, Event, Trajectory

LOG = logging.getLogger("ringnav.runtime")

#: The per-robot signals a fleet replica records beyond :data:`FLEET_SIGNALS`.
FLEET_RUNTIME_SIGNALS: tuple[str, ...] = (*RUNTIME_SIGNALS, "robots_touched")

Progress = Callable[[int, int], None]


class World(Protocol):
    """What the fleet runtime needs of the shared physics (see
    :class:`~ringnav.plants.mujoco_world.MujocoWorld`)."""

    def step(self, n: int) -> None:
        """Advance ``n`` physics steps."""
        ...

    def take_touched(self) -> np.ndarray:
        """``(N, N)``: which robots touched since the previous call."""
        ...


@dataclass(frozen=True, kw_only=True)
class FleetReplicaRun:
    """A fleet replica run: the fleet record, each robot's events and gyro bias, the contacts.

    ``contacts`` is the number of contact onsets between the bodies of two robots
    (every pair, each touch counted once), ``contact_time`` the seconds with at
    least one such contact (at the world's checks).
    """

    trajectory: FleetTrajectory
    events: tuple[tuple[Event, ...], ...]
    gyro_bias: tuple[float, ...]
    contacts: int = 0
    contact_time: float = 0.0
    params: Mapping[str, Any] = field(default_factory=dict)

    def robot(self, i: int) -> Trajectory:
        """Robot ``i`` as a single runtime run (the signals of ``run_runtime``)."""
        traj = self.trajectory
        sig = {name: traj.signals[name][i] for name in (*SIGNALS[1:], *RUNTIME_SIGNALS)}
        return Trajectory(
            signals={"t": traj.t, **sig}, status=traj.status, message=traj.message,
            params={**self.params, "runtime.gyro_bias_estimate": self.gyro_bias[i]},
            events=self.events[i],
        )  # fmt: skip


def _reset_robot(state: Any, fresh: Any, i: int) -> Any:
    """The law's state with robot ``i``'s part started afresh (after a watchdog stop)."""
    if state is None:
        return None
    if isinstance(state, np.ndarray):
        out = state.copy()
        out[i] = fresh[i]
        return out
    if dataclasses.is_dataclass(state) and not isinstance(state, type):
        parts = {
            f.name: _reset_robot(getattr(state, f.name), getattr(fresh, f.name), i)
            for f in dataclasses.fields(state)
        }
        return dataclasses.replace(state, **parts)
    return fresh


def _calibrate(
    world: World,
    robots: Sequence[SimulatedRobot],
    q0: FloatArray,
    encoders: EncoderParams,
    config: RuntimeConfig,
) -> tuple[list[Any], tuple[float, ...], float, list[OdometryParams], list[Any]]:
    """Every robot at rest for ``config.calibration_time``: the calibration batches, the
    gyro biases, the time after it, each robot's odometry parameters and first estimate
    (at its known start pose ``q0[i]``)."""
    for r in robots:
        r.send(0.0, 0.0)
    step_together(robots, robots[0].now() + config.calibration_time, world.step)
    cal = [r.read() for r in robots]
    biases = tuple(gyro_bias(b, config.calibration_time) for b in cal)
    t0 = robots[0].now()
    est_p, est = [], []
    for i, b in enumerate(cal):
        c0 = (b.encoders[-1].left, b.encoders[-1].right) if b.encoders else (0, 0)
        est_p.append(OdometryParams(
            geometry=robots[0].geometry, encoders=encoders, gyro_bias=biases[i],
            max_gyro_gap=config.max_gyro_gap,
        ))  # fmt: skip
        x, y, theta = (float(v) for v in q0[i])
        est.append(init_estimate(x, y, theta, t0, int(c0[0]), int(c0[1])))
    world.take_touched()
    return cal, biases, t0, est_p, est


def _commands(
    u_filtered: FloatArray,
    age: FloatArray,
    t: float,
    prev_u: FloatArray,
    config: RuntimeConfig,
    stale_since: list[float | None],
    events: list[list[Event]],
    cstate: Any,
    ctrl: Any,
) -> tuple[FloatArray, np.ndarray, Any]:
    """Each robot's command through its watchdog and limiter: zero while its estimate is
    older than ``cmd_vel_timeout`` (``stale_since``, ``events``: its stop and resume, in
    place), else the filtered input (the law's state of a robot that resumes is reset);
    the commands, who is held by its watchdog, and the law's state."""
    n_rob = u_filtered.shape[0]
    u = np.empty((n_rob, 2))
    held = np.zeros(n_rob, dtype=bool)
    for i in range(n_rob):
        if age[i] > config.cmd_vel_timeout:
            target = (0.0, 0.0)
            if stale_since[i] is None:
                stale_since[i] = t
                events[i].append(Event(t=t, kind="watchdog_stop"))
                LOG.warning(
                    "robot %d, t=%.3f s: estimate is %.3f s old (> cmd_vel_timeout %.3g s): "
                    "commanding zero", i, t, age[i], config.cmd_vel_timeout,
                )  # fmt: skip
        else:
            if stale_since[i] is not None:
                events[i].append(Event(t=t, kind="watchdog_resume"))
                LOG.warning("robot %d, t=%.3f s: fresh estimate again; control resumes", i, t)
                stale_since[i] = None
                cstate = _reset_robot(cstate, ctrl.init((n_rob,)), i)
            target = (float(u_filtered[i, 0]), float(u_filtered[i, 1]))
        held[i] = stale_since[i] is not None
        u[i] = config.limits.limit(target[0], target[1], (prev_u[i, 0], prev_u[i, 1]), config.dt)
    return u, held, cstate


def _replica_run(
    traj: FleetTrajectory,
    world: World,
    robot: SimulatedRobot,
    events: list[list[Event]],
    biases: tuple[float, ...],
) -> FleetReplicaRun:
    """The run's record with the world's contacts (their seconds from ``robot``'s plant step)."""
    return FleetReplicaRun(
        trajectory=traj,
        events=tuple(tuple(ev) for ev in events),
        gyro_bias=biases,
        contacts=int(getattr(world, "contacts", 0)),
        contact_time=float(getattr(world, "contact_steps", 0)) * robot.plant.params.timestep,
        params=dict(traj.params),
    )


def _sense(
    world: World,
    robots: Sequence[SimulatedRobot],
    until: float,
    est: list[Any],
    est_p: list[OdometryParams],
) -> tuple[Any, list[Any], list[Any], FloatArray, FloatArray]:
    """Step the world to ``until`` and read every robot: the bodies touched since the last
    sample, the sensor batches, the updated estimates, their poses ``(N, 3)`` and ages, s."""
    step_together(robots, until, world.step)
    touched = world.take_touched()
    batches = [r.read() for r in robots]
    est = [apply_batch(e, b, p) for e, b, p in zip(est, batches, est_p, strict=True)]
    now = robots[0].now()
    q_hat = np.array([(e.x, e.y, e.theta) for e in est])
    age = np.array([now - e.t_pose for e in est])
    return touched, batches, est, q_hat, age


def _drive(robots: Sequence[SimulatedRobot], u: FloatArray) -> tuple[list[Any], FloatArray]:
    """Each robot's true state, then its command ``u[i]`` as wheel speeds (sent)."""
    truth = [r.truth() for r in robots]
    wheels = np.array([wheel_speeds(float(v), float(w), robots[0].geometry) for v, w in u])
    for r, (wl, wr) in zip(robots, wheels, strict=True):
        r.send(float(wl), float(wr))
    return truth, wheels


def _mean_gyro(batches: Sequence[Any], cal: Sequence[Any], first: bool) -> FloatArray:
    """Each robot's mean gyro rate of the sample's batch (the first sample: the last of the
    calibration's), rad/s; NaN without one."""
    return np.array([
        math.fsum(m.gyro_z for m in raw) / len(raw) if raw else math.nan
        for raw in (b.imu or (cb.imu[-1:] if first else ()) for b, cb in
                    zip(batches, cal, strict=True))
    ])  # fmt: skip


def _advance_references(
    fleet: Fleet,
    s: FloatArray,
    t: float,
    h: float,
    sub: int,
    slots: Slots,
    c: Coordinated,
    go: FloatArray,
) -> FloatArray:
    """The oscillator states ``s`` after ``sub`` RK4 steps of ``h`` s from ``t`` with the
    sample's decision ``c`` held; ``go`` (N, 1) is 0 for a reference held by its robot's
    watchdog. A runaway reference is stopped at the next sample."""

    def rhs(tau: float, z: FloatArray) -> FloatArray:
        dz = fleet.reference_rhs(z, slots.order, slots.delta, c.psi, c.heard, c.held)
        return np.asarray(go * dz)

    with np.errstate(all="ignore"):
        for j in range(sub):
            s = rk4_step(rhs, t + j * h, s, h)
    return s


def run_fleet_runtime(
    world: World,
    robots: Sequence[SimulatedRobot],
    fleet: Fleet,
    q0: FloatArray,
    s0: FloatArray,
    encoders: EncoderParams,
    config: RuntimeConfig,
    *,
    params: Mapping[str, Any] | None = None,
    progress: Progress | None = None,
) -> FleetReplicaRun:
    """Calibrate every robot at rest, then run the N loops for ``config.t_final`` seconds.

    ``robots`` share ``world`` and start at ``q0`` ``(N, 3)`` (the known start poses
    that initialize the estimates); ``s0`` ``(N, 2)`` are the oscillator states.
    """
    q0 = np.asarray(q0, dtype=np.float64)
    s = np.asarray(s0, dtype=np.float64).copy()
    n_rob = len(robots)
    cal, biases, t0, est_p, est = _calibrate(world, robots, q0, encoders, config)

    ctrl = fleet.controller
    n, dt = config.n_steps, config.dt
    sub = max(1, math.ceil(dt / config.reference_step - 1e-9))
    h_ref = dt / sub
    names = (*FLEET_SIGNALS, *FLEET_RUNTIME_SIGNALS)
    out = {name: np.full((n_rob, n + 1), np.nan) for name in names}
    _, joins, slots = start_joins(fleet, s)
    cstate = ctrl.init((n_rob,))
    prev_u = np.zeros((n_rob, 2))
    stale_since: list[float | None] = [None] * n_rob
    events: list[list[Event]] = [[] for _ in range(n_rob)]
    theta_r_prev: FloatArray | None = None
    status, message = STATUS_OK, "completed"
    report_every = max(1, n // 100)

    for k in range(n + 1):
        t = k * dt
        touched, batches, est, q_hat, age = _sense(world, robots, t0 + t, est, est_p)
        with np.errstate(all="ignore"):  # a runaway reference is caught below
            c = coordinate(fleet, t, q_hat, s, joins=joins, slots=slots, cstate=cstate, dt=dt)
        joins, cstate, sig = c.joins, c.cstate, c.sig
        if not (np.all(np.isfinite(s)) and np.all(np.hypot(sig.x_r, sig.y_r) < 1e6)):
            status, message = (
                STATUS_DIVERGED,
                (f"reference state non-finite or beyond 1e6 m at t = {t:g} s"),
            )
            break
        theta_r_prev = theta_r = (
            sig.theta_r if theta_r_prev is None else nearest_turn(sig.theta_r, theta_r_prev)
        )
        u, held, cstate = _commands(c.u, age, t, prev_u, config, stale_since, events, cstate, ctrl)
        cut = np.where(held[:, None], 0.0, c.u_nom - c.u)  # what the filter took off
        truth, wheels = _drive(robots, u)
        q = np.array([(tr.x, tr.y, tr.theta) for tr in truth])
        e = body_frame_errors(q, sig.x_r, sig.y_r, sig.theta_r)
        v_true = np.array([tr.v for tr in truth])
        omega_true = np.array([tr.omega for tr in truth])
        row = {
            "x": q[:, 0], "y": q[:, 1], "theta": q[:, 2], "x_r": sig.x_r, "y_r": sig.y_r,
            "theta_r": theta_r, "v_r": sig.v_r, "omega_r": sig.omega_r, "e1": e[:, E1],
            "e2": e[:, E2], "e3": e[:, E3], "v": u[:, 0], "omega": u[:, 1],
            "d1": v_true - prev_u[:, 0], "d2": omega_true - prev_u[:, 1],
            "V": ctrl.lyapunov(e), "lambda": c.lam, "v_nom": u[:, 0] + cut[:, 0],
            "omega_nom": u[:, 1] + cut[:, 1], "filtered": c.changed, "infeasible": c.infeasible,
            "heard": c.heard, "x_hat": q_hat[:, 0], "y_hat": q_hat[:, 1],
            "theta_hat": q_hat[:, 2], "e1_hat": c.e[:, E1], "e2_hat": c.e[:, E2],
            "e3_hat": c.e[:, E3], "est_pos_error": np.hypot(q_hat[:, 0] - q[:, 0],
                                                            q_hat[:, 1] - q[:, 1]),
            "est_theta_error": wrap(q_hat[:, 2] - q[:, 2]),
            "wheel_cmd_left": wheels[:, 0], "wheel_cmd_right": wheels[:, 1],
            "wheel_speed_left": [tr.wheel_speed_left for tr in truth],
            "wheel_speed_right": [tr.wheel_speed_right for tr in truth],
            "v_true": v_true, "omega_true": omega_true, "estimate_age": age,
            "watchdog": held, "gyro_z": _mean_gyro(batches, cal, k == 0),
            "wheel_pos_left": [ex.counts_left * encoders.radians_per_count for ex in est],
            "wheel_pos_right": [ex.counts_right * encoders.radians_per_count for ex in est],
            "robots_touched": np.sum(touched, axis=1),
        }  # fmt: skip
        for name, value in row.items():
            out[name][:, k] = value
        prev_u = u
        if not (np.all(np.isfinite(q)) and np.all(np.hypot(q[:, 0], q[:, 1]) < 1e6)):
            status, message = STATUS_DIVERGED, f"robot state non-finite at t = {t:g} s"
            break
        if k == n:
            break
        go = np.where(held & config.hold_reference, 0.0, 1.0)[:, None]
        s = _advance_references(fleet, s, t, h_ref, sub, slots, c, go)
        if progress is not None and k % report_every == 0:
            progress(k, n)
    if progress is not None:
        progress(n, n)
    traj = fleet_record(fleet, out, dt, slots.order, status, message, params or {})
    return _replica_run(traj, world, robots[0], events, biases)
