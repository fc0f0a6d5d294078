"""The runtime: one fixed-rate control loop, the code that would run on the Jetson.

Every control period ``dt`` the loop

1. waits for the period's start (:meth:`Robot.wait_until`),
2. reads the sensor samples that arrived and folds them into the odometry
   estimate (:mod:`ringnav.estimation.odometry`),
3. evaluates the reference generator and the law (26)-(27) (any
   :class:`~ringnav.controllers.base.Controller`, with its sign mode and its
   state, e.g. the drift observer's estimate) on the *estimated* pose,
4. limits ``(v, omega)`` as diff_drive_controller does
   (:mod:`ringnav.runtime.limits`), converts them to wheel speeds
   ``(v -+ omega b/2)/r`` and sends them,
5. advances the reference state by one period (RK4).

Watchdog: when the estimate is older than ``cmd_vel_timeout`` (no encoder
sample for that long), the loop commands zero (through the acceleration
limits, so the robot brakes as hard as allowed), logs a warning on the
``ringnav.runtime`` logger and records a ``watchdog_stop`` event; a
``watchdog_resume`` event follows when fresh data return. With
``hold_reference`` the reference stands still while the robot is held.

Besides the pose estimate, the record keeps what the sensors said: ``gyro_z``,
the mean of the raw gyro samples read in the period (bias and noise included,
NaN when none arrived; at t = 0 the last sample of the calibration), and
``wheel_pos_left``/``wheel_pos_right``, the wheel angles of the last encoder
counts used (rad).

When the robot is simulated (it has ``truth()``), the record carries the true
pose as ``x, y, theta`` and the true errors ``e1, e2, e3``; the estimate and the
errors the controller saw are the extra signals ``x_hat ... e3_hat``.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ringnav.controllers.base import Controller
from ringnav.controllers.errors import body_frame_errors
from ringnav.core.angles import nearest_turn, wrap
from ringnav.core.errors import ConfigError, require_fields
from ringnav.core.fastmath import ARGUMENT_BOUND
from ringnav.core.progress import Progress
from ringnav.estimation.odometry import (
    OdometryEstimate,
    OdometryParams,
    apply_batch,
    init_estimate,
)
from ringnav.plants.physical import Truth
from ringnav.plants.robot import ImuSample, Robot, SensorBatch
from ringnav.references.base import FloatArray, Reference, ReferenceSignals
from ringnav.runtime.limits import DiffDriveLimits, wheel_speeds
from ringnav.sensors.encoders import EncoderParams
from ringnav.sim.rk4 import rk4_step
from ringnav.sim.trajectory import SIGNALS, STATUS_DIVERGED, STATUS_OK, Event, Trajectory

LOG = logging.getLogger("ringnav.runtime")

#: Signals a runtime run records beyond :data:`~ringnav.sim.trajectory.SIGNALS`.
RUNTIME_SIGNALS: tuple[str, ...] = (
    "x_hat",
    "y_hat",
    "theta_hat",
    "e1_hat",
    "e2_hat",
    "e3_hat",
    "est_pos_error",
    "est_theta_error",
    "wheel_cmd_left",
    "wheel_cmd_right",
    "wheel_speed_left",
    "wheel_speed_right",
    "v_true",
    "omega_true",
    "estimate_age",
    "watchdog",
    "gyro_z",
    "wheel_pos_left",
    "wheel_pos_right",
)


@dataclass(frozen=True, slots=True, kw_only=True)
class RuntimeConfig:
    """Settings of the control loop.

    Parameters
    ----------
    t_final : float
        Run length after calibration, s (> 0).
    dt : float
        Control period, s (> 0); ``t_final`` is a whole number of periods.
    limits : DiffDriveLimits
        ``linear.x`` / ``angular.z`` velocity and acceleration limits.
    cmd_vel_timeout : float
        Largest estimate age before the watchdog commands zero, s (> 0).
        diff_drive_controller's default is 0.5 s.
    calibration_time : float
        Seconds at rest before the run to measure the gyro bias (>= 0).
    reference_step : float
        Largest RK4 step of the reference generator, s (> 0).
    max_gyro_gap : float
        Longest gyro gap the estimator bridges with the gyro, s (> 0); see
        :mod:`ringnav.estimation.odometry`.
    hold_reference : bool
        Freeze the reference while the watchdog holds the robot, so that the
        robot resumes where it stopped instead of chasing a reference that ran on.
    """

    t_final: float
    dt: float
    limits: DiffDriveLimits = field(default_factory=DiffDriveLimits)
    cmd_vel_timeout: float = 0.5
    calibration_time: float = 1.0
    reference_step: float = 0.02
    hold_reference: bool = False
    max_gyro_gap: float = 0.05

    def __post_init__(self) -> None:
        require_fields(
            self,
            positive=("t_final", "dt", "cmd_vel_timeout", "reference_step", "max_gyro_gap"),
        )
        if not self.calibration_time >= 0:
            raise ConfigError("calibration_time", f"must be >= 0, got {self.calibration_time!r}")
        n = self.t_final / self.dt
        if abs(n - round(n)) > 1e-6 * max(1.0, n) or round(n) < 1:
            raise ConfigError(
                "t_final",
                f"must be a whole number (>= 1) of control periods $dt = {self.dt}, "
                f"got {self.t_final}",
                mentions=("dt",),
            )

    @property
    def n_steps(self) -> int:
        """Number of control periods."""
        return round(self.t_final / self.dt)


@dataclass(frozen=True, slots=True)
class Step:
    """One control period's decision: the limited command and what it was made from."""

    v: float
    omega: float
    reference: ReferenceSignals
    theta_r: float
    errors: FloatArray
    age: float
    stale: bool
    target: tuple[float, float] = (0.0, 0.0)

    @property
    def limited(self) -> bool:
        """True when the limits changed the law's command (not while stale)."""
        return not self.stale and (self.v, self.omega) != self.target


class ControlCore:
    """The part of the loop that decides: reference, law, watchdog and limits.

    It is the same for every source of the pose: :func:`run_runtime` feeds it the
    odometry + gyro estimate of a :class:`Robot`, the ROS 2 node
    (:mod:`ringnav.ros2.node`) the poses of ``nav_msgs/Odometry`` messages.

    Every period, :meth:`command` evaluates the reference at ``t``, and, when the
    pose is fresh (``age <= cmd_vel_timeout``), the law on it; when stale, the
    target is zero (a ``watchdog_stop`` event and a warning, then
    ``watchdog_resume`` when fresh data return, with the law's memory reset).
    The target goes through the diff_drive limits from the previous command.
    :meth:`advance` then moves the reference by one period (RK4), or holds it
    while the watchdog holds the robot if ``hold_reference``.

    With ``hard_stop`` a stale pose commands exactly zero at once, instead of
    braking through the acceleration limits: for a node whose command goes to a
    controller that applies its own limits (diff_drive_controller), so that no
    motion is ever commanded on stale data.
    """

    def __init__(
        self,
        reference: Reference,
        s0: FloatArray,
        controller: Controller,
        config: RuntimeConfig,
        *,
        hard_stop: bool = False,
    ) -> None:
        self.reference, self.controller, self.config = reference, controller, config
        self.hard_stop = hard_stop
        self.sub = max(1, math.ceil(config.dt / config.reference_step - 1e-9))
        self.h_ref = config.dt / self.sub
        self.s = reference.normalize(np.asarray(s0, dtype=np.float64).copy())
        self.cstate = controller.init(())
        self.prev_u = (0.0, 0.0)
        self.theta_r_prev: float | None = None
        self.stale_since: float | None = None
        self.events: list[Event] = []
        self.law_failed = False

    def command(self, t: float, pose: tuple[float, float, float], age: float) -> Step | None:
        """The limited ``(v, omega)`` at run time ``t`` for a pose ``age`` s old;
        None when the reference has run away (non-finite or beyond 1e6 m)."""
        config, controller = self.config, self.controller
        with np.errstate(all="ignore"):  # a runaway reference is checked just below
            sig = self.reference.signals(t, self.s)
        x_r, y_r = float(sig.x_r), float(sig.y_r)
        if not (math.isfinite(x_r) and math.isfinite(y_r) and math.hypot(x_r, y_r) < 1e6):
            # A reference that runs away (a VdP started far from its ring with a large
            # eps) ends the run, as in the sampled engine.
            return None
        theta_r = float(sig.theta_r)
        if self.theta_r_prev is not None:
            theta_r = float(nearest_turn(theta_r, self.theta_r_prev))
        self.theta_r_prev = theta_r
        q_hat = np.array(pose)
        e_hat = body_frame_errors(q_hat, sig.x_r, sig.y_r, sig.theta_r)
        if age > config.cmd_vel_timeout:
            target = (0.0, 0.0)
            if self.stale_since is None:
                self.stale_since = t
                self.events.append(Event(t=t, kind="watchdog_stop"))
                LOG.warning(
                    "t=%.3f s: estimate is %.3f s old (> cmd_vel_timeout %.3g s): commanding zero",
                    t,
                    age,
                    config.cmd_vel_timeout,
                )
        else:
            if self.stale_since is not None:
                self.events.append(Event(t=t, kind="watchdog_resume"))
                LOG.warning("t=%.3f s: fresh estimate again; control resumes", t)
                self.stale_since = None
                # The law's memory (e.g. a drift estimate) predates the stop: start afresh.
                self.cstate = controller.init(())
            with np.errstate(all="ignore"):  # a runaway law output is checked just below
                u, self.cstate = controller.step(q_hat, e_hat, sig, config.dt, self.cstate)
            target = (float(u[0]), float(u[1]))
            # (at or beyond the accuracy contract's bound counts as non-finite)
            if not all(math.isfinite(c) and abs(c) < ARGUMENT_BOUND for c in target):
                # A law that returns NaN or a runaway command (a non-finite pose from a
                # caller, gains beyond the accuracy contract) commands zero instead: the
                # limiter's previous command, and so every later one, stays finite.
                if not self.law_failed:
                    self.law_failed = True
                    self.events.append(Event(t=t, kind="law_nonfinite"))
                    LOG.warning("t=%.3f s: the law returned %r: commanding zero", t, target)
                target = (0.0, 0.0)
                self.cstate = controller.init(())
            else:
                self.law_failed = False
        if self.hard_stop and self.stale_since is not None:
            v, w = 0.0, 0.0
        else:
            v, w = config.limits.limit(target[0], target[1], self.prev_u, config.dt)
        self.prev_u = (v, w)
        return Step(
            v=v,
            omega=w,
            reference=sig,
            theta_r=theta_r,
            errors=e_hat,
            age=age,
            stale=self.stale_since is not None,
            target=target,
        )

    @property
    def stale(self) -> bool:
        """True while the watchdog holds the robot."""
        return self.stale_since is not None

    def advance(self, t: float) -> None:
        """Move the reference on by one period from ``t`` (held while stale if asked)."""
        if self.stale_since is None or not self.config.hold_reference:
            with np.errstate(all="ignore"):  # a runaway reference is stopped at the next sample
                for j in range(self.sub):
                    self.s = rk4_step(self.reference.rhs, t + j * self.h_ref, self.s, self.h_ref)
            self.s = self.reference.normalize(self.s)


def calibrate_gyro(robot: Robot, duration: float) -> tuple[float, SensorBatch]:
    """Hold still for ``duration`` s and return the mean gyro reading (the bias) and
    everything read. With no gyro sample the bias is 0 (and a warning is logged)."""
    robot.send(0.0, 0.0)
    robot.wait_until(robot.now() + duration)
    batch = robot.read()
    return gyro_bias(batch, duration), batch


def gyro_bias(batch: SensorBatch, duration: float) -> float:
    """The mean gyro reading of a batch read at rest over ``duration`` s (0, and a
    warning, when it holds no gyro sample)."""
    if not batch.imu:
        if duration > 0:
            LOG.warning("gyro calibration: no gyro sample in %.3g s; bias taken as 0", duration)
        return 0.0
    return float(np.mean([s.gyro_z for s in batch.imu]))


def calibrated_odometry(
    robot: Robot, encoders: EncoderParams, calibration_time: float, max_gyro_gap: float
) -> tuple[SensorBatch, OdometryParams]:
    """Calibrate the gyro at rest for ``calibration_time`` s: the batch read meanwhile
    (its last encoder counts start the estimate) and the estimator's parameters."""
    bias, cal = calibrate_gyro(robot, calibration_time)
    if not cal.encoders:
        LOG.warning("no encoder sample before the run; counts assumed to start at 0")
    est_p = OdometryParams(
        geometry=robot.geometry,
        encoders=encoders,
        gyro_bias=bias,
        max_gyro_gap=max_gyro_gap,
    )
    return cal, est_p


def _mean_gyro(imu: Sequence[ImuSample]) -> float:
    """The mean gyro reading of ``imu``, rad/s (NaN when it is empty)."""
    return math.fsum(m.gyro_z for m in imu) / len(imu) if imu else math.nan


def _record_step(
    rec: dict[str, FloatArray],
    k: int,
    step: Step,
    est: OdometryEstimate,
    wheels: tuple[float, float],
    rad: float,
) -> None:
    """Record sample ``k`` of the loop's side: reference, command, estimate, wheel
    commands and positions (``rad`` radians per encoder count), age and watchdog."""
    sig = step.reference
    rec["x_r"][k], rec["y_r"][k] = float(sig.x_r), float(sig.y_r)
    rec["theta_r"][k], rec["v_r"][k], rec["omega_r"][k] = step.theta_r, sig.v_r, sig.omega_r
    rec["v"][k], rec["omega"][k] = step.v, step.omega
    rec["x_hat"][k], rec["y_hat"][k], rec["theta_hat"][k] = est.x, est.y, est.theta
    rec["e1_hat"][k], rec["e2_hat"][k], rec["e3_hat"][k] = step.errors
    rec["wheel_cmd_left"][k], rec["wheel_cmd_right"][k] = wheels
    rec["estimate_age"][k] = step.age
    rec["watchdog"][k] = 1.0 if step.stale else 0.0
    rec["wheel_pos_left"][k], rec["wheel_pos_right"][k] = (
        est.counts_left * rad,
        est.counts_right * rad,
    )


def _record_truth(
    rec: dict[str, FloatArray],
    k: int,
    tr: Truth,
    at: tuple[Step, OdometryEstimate, tuple[float, float]],
    controller: Controller,
) -> None:
    """Record sample ``k`` of the ground truth ``tr`` against the step's reference, the
    estimate and the command held over the previous period (``at``)."""
    step, est, prev_u = at
    sig = step.reference
    q = np.array([tr.x, tr.y, tr.theta])
    e = body_frame_errors(q, sig.x_r, sig.y_r, sig.theta_r)
    rec["x"][k], rec["y"][k], rec["theta"][k] = tr.x, tr.y, tr.theta
    rec["e1"][k], rec["e2"][k], rec["e3"][k] = e
    rec["V"][k] = float(controller.lyapunov(e))
    rec["v_true"][k], rec["omega_true"][k] = tr.v, tr.omega
    # What the unicycle (1)-(3) would call a matched disturbance: the true
    # velocity minus the command held over the previous period.
    rec["d1"][k], rec["d2"][k] = tr.v - prev_u[0], tr.omega - prev_u[1]
    rec["wheel_speed_left"][k], rec["wheel_speed_right"][k] = (
        tr.wheel_speed_left,
        tr.wheel_speed_right,
    )
    rec["est_pos_error"][k] = math.hypot(est.x - tr.x, est.y - tr.y)
    rec["est_theta_error"][k] = float(wrap(est.theta - tr.theta))


def run_runtime(
    robot: Robot,
    reference: Reference,
    s0: FloatArray,
    controller: Controller,
    pose0: tuple[float, float, float],
    encoders: EncoderParams,
    config: RuntimeConfig,
    *,
    params: Mapping[str, Any] | None = None,
    progress: Progress | None = None,
) -> Trajectory:
    """Calibrate, then run the fixed-rate loop for ``config.t_final`` seconds.

    Parameters
    ----------
    robot : Robot
        Simulated or real; ground truth is recorded when it has ``truth()``.
    reference, s0 : the reference generator and its start state.
    controller : Controller
        E.g. :class:`~ringnav.controllers.law.SlidingModeController`.
    pose0 : (x, y, theta)
        The known start pose that initializes the estimate.
    encoders : EncoderParams
        Encoder resolution the estimator converts counts with.
    config : RuntimeConfig

    Returns
    -------
    Trajectory
        One sample per control period; see the module docstring for the signals.
    """
    cal, est_p = calibrated_odometry(robot, encoders, config.calibration_time, config.max_gyro_gap)
    t0 = robot.now()
    c0 = (cal.encoders[-1].left, cal.encoders[-1].right) if cal.encoders else (0, 0)
    est = init_estimate(*pose0, t0, *c0)
    rad = encoders.radians_per_count
    truth_of: Callable[[], Truth] | None = getattr(robot, "truth", None)

    n, dt = config.n_steps, config.dt
    names = SIGNALS + RUNTIME_SIGNALS
    rec = {k: np.full(n + 1, np.nan) for k in names}
    rec["t"] = np.arange(n + 1) * dt
    core = ControlCore(reference, s0, controller, config)
    status, message = STATUS_OK, "completed"
    report_every = max(1, n // 100)

    for k in range(n + 1):
        t = k * dt
        robot.wait_until(t0 + t)
        batch = robot.read()
        est = apply_batch(est, batch, est_p)
        prev_u = core.prev_u
        step = core.command(t, (est.x, est.y, est.theta), robot.now() - est.t_pose)
        if step is None:
            status = STATUS_DIVERGED
            message = f"reference state non-finite or beyond 1e6 m at t = {t:g} s"
            break
        wl, wr = wheel_speeds(step.v, step.omega, robot.geometry)
        robot.send(wl, wr)
        _record_step(rec, k, step, est, (wl, wr), rad)
        # the sensor as it reads, bias and noise included (at t = 0 the calibration
        # has read everything so far: its last sample)
        rec["gyro_z"][k] = _mean_gyro(batch.imu or (cal.imu[-1:] if k == 0 else ()))
        if truth_of is not None:
            tr = truth_of()
            _record_truth(rec, k, tr, (step, est, prev_u), controller)
            if not (math.isfinite(tr.x) and math.isfinite(tr.y) and math.hypot(tr.x, tr.y) < 1e6):
                status, message = STATUS_DIVERGED, f"robot state non-finite at t = {t:g} s"
                break
        if k == n:
            break
        core.advance(t)
        if progress is not None and k % report_every == 0:
            progress(k, n)
    if progress is not None:
        progress(n, n)
    if truth_of is None:
        # No ground truth (hardware): the estimate is the best record of the pose.
        for a in ("x", "y", "theta", "e1", "e2", "e3"):
            rec[a] = rec[f"{a}_hat"].copy()
    meta = dict(params or {})
    meta["runtime.gyro_bias_estimate"] = est_p.gyro_bias
    return Trajectory(
        signals=rec, status=status, message=message, params=meta, events=tuple(core.events)
    )
