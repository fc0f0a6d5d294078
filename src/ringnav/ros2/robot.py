"""``ringnav ros2-robot SCENARIO``: the simulated robot, served over ROS 2.

What Gazebo with ros2_control's diff_drive_controller gives a controller, from
the scenario's robot replica (``plant.kind`` kinematic or mujoco) stepped in
real time:

* it subscribes to ``/cmd_vel`` (``geometry_msgs/TwistStamped``, or ``Twist``) and
  drives the wheels at ``((v - omega b/2)/r, (v + omega b/2)/r)``; a command older
  than ``cmd_vel_timeout`` (0.5 s, diff_drive_controller's default) stops them;
* every encoder sample (100 Hz by default) it folds the simulated encoders and
  gyro into the on-board odometry + gyro estimate (the gyro calibrated at rest
  first, as the runtime does) and publishes ``/odom`` (pose in ``odom``, twist in
  ``base_link``, with the covariance of the estimator's noise model,
  :mod:`ringnav.estimation.covariance`), ``/tf`` (odom -> base_link) and
  ``/joint_states`` (encoder angles and speeds of both wheels);
* every gyro sample it publishes ``/imu`` (the raw gyro, bias and noise included,
  stamped at its measurement time);
* with ``truth`` it also publishes ``/ground_truth/odom`` (only a simulation has it).

Stamps are this machine's wall clock (``time.time_ns``) at the robot time of each
sample.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable, Collection
from dataclasses import dataclass
from typing import Any

from ringnav.core.errors import ConfigError, require_fields
from ringnav.estimation.covariance import PoseCovariance, twist_covariance
from ringnav.estimation.odometry import OdometryEstimate, apply_batch, init_estimate
from ringnav.io.kinematics import STANDARD_GRAVITY
from ringnav.plants.robot import ImuSample
from ringnav.ros2.contract import SENSOR_QOS, Qos, check_frame
from ringnav.ros2.end import EndOptions, RosEnd
from ringnav.ros2.inputs import InputCounts, check_command, guarded
from ringnav.ros2.transport import Ros2Session
from ringnav.runtime.limits import DiffDriveLimits, wheel_speeds
from ringnav.runtime.loop import calibrated_odometry
from ringnav.scenarios.build_robot import (
    build_odometry_noise,
    build_robot,
    build_sensors,
)
from ringnav.scenarios.loader import Scenario


@dataclass(frozen=True, slots=True, kw_only=True)
class RobotOptions(EndOptions):
    """Topics, frames and QoS of the simulated robot (ROS-like defaults)."""

    imu_topic: str = "/imu"
    joint_states_topic: str = "/joint_states"
    tf_topic: str = "/tf"
    truth_topic: str = "/ground_truth/odom"
    truth: bool = True
    imu_qos: Qos = SENSOR_QOS
    cmd_vel_timeout: float = 0.5
    cmd_vel_frames: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        EndOptions.__post_init__(self)
        for frame in self.cmd_vel_frames:
            check_frame("cmd_vel_frames", frame)
        require_fields(self, positive=("cmd_vel_timeout",))


class _Command:
    """The newest ``/cmd_vel`` and its receive time, shared with the transport's threads.

    A command is checked first (:func:`~ringnav.ros2.inputs.check_command`): a bad
    one (non-finite, or in another frame) is dropped and counted, and **stops the
    wheels** (the held command becomes zero, as if it had timed out): the robot
    never drives on it and never dies of it. A valid one is clamped to the
    scenario's ``linear.x`` / ``angular.z`` velocity limits, as
    diff_drive_controller does.
    """

    def __init__(
        self,
        limits: DiffDriveLimits,
        *,
        topic: str = "/cmd_vel",
        msgtype: str = "geometry_msgs/msg/TwistStamped",
        frames: Collection[str] = ("", "base_link"),
        counts: InputCounts | None = None,
    ) -> None:
        self.lock = threading.Lock()
        self.limits, self.topic, self.frames = limits, topic, frozenset(frames)
        self.msgtype = msgtype
        self.counts = counts if counts is not None else InputCounts()
        self.v = self.omega = 0.0
        self.t_recv = -math.inf
        self.count = 0

    def update(self, msg: Any, t_recv: float) -> None:
        why = guarded(lambda: check_command(msg, self.frames))
        if why is not None:
            self.counts.drop(self.topic, self.msgtype, why)
            with self.lock:
                self.v = self.omega = 0.0
            return
        twist = getattr(msg, "twist", msg)  # TwistStamped or Twist
        v = self.limits.linear_x.clamp(float(twist.linear.x))
        omega = self.limits.angular_z.clamp(float(twist.angular.z))
        with self.lock:
            self.v, self.omega = v, omega
            self.t_recv = t_recv
            self.count += 1

    def get(self) -> tuple[float, float, float]:
        with self.lock:
            return self.v, self.omega, self.t_recv


class RobotServer(RosEnd[RobotOptions]):
    """The simulated robot of a scenario behind ROS 2 topics (a Zenoh or an rclpy session)."""

    def _check(self, sc: Scenario) -> None:
        if sc.config.plant.kind == "ideal":
            raise ConfigError(
                "plant.kind",
                "ros2-robot serves a robot replica: set plant.kind=kinematic or mujoco",
            )

    def _open(self, options: RobotOptions) -> None:
        sc, session = self.sc, self.session
        self.robot = build_robot(sc)
        self.encoders, _, _ = build_sensors(sc)
        self.noise = build_odometry_noise(sc)
        q = options.qos
        self.odom_pub = session.publisher(options.odom_topic, "nav_msgs/msg/Odometry", q)
        self.tf_pub = session.publisher(options.tf_topic, "tf2_msgs/msg/TFMessage", q)
        self.js_pub = session.publisher(options.joint_states_topic, "sensor_msgs/msg/JointState", q)
        self.imu_pub = session.publisher(options.imu_topic, "sensor_msgs/msg/Imu", options.imu_qos)
        self.truth_pub = (
            session.publisher(options.truth_topic, "nav_msgs/msg/Odometry", q)
            if options.truth
            else None
        )
        cmd_type = options.cmd_vel_type
        self.command = _Command(
            self.config.limits,
            topic=options.cmd_vel_topic,
            msgtype=cmd_type,
            frames=("", options.base_frame, *options.cmd_vel_frames),
            counts=self.inputs,
        )
        other = "TwistStamped" if not options.cmd_vel_stamped else "Twist"
        flag = "without --twist" if not options.cmd_vel_stamped else "with --twist"
        hint = f" (for geometry_msgs/msg/{other} run ringnav ros2-robot {flag})"
        if isinstance(session, Ros2Session):
            session.subscribe(options.cmd_vel_topic, cmd_type, self.command.update, q, hint=hint)
        else:
            session.subscribe(options.cmd_vel_topic, cmd_type, self.command.update, q)

    def run(
        self, stop: threading.Event | None = None, log: Callable[[str], None] | None = None
    ) -> int:
        """Serve until ``duration`` or ``stop``; returns the number of odometry messages."""
        stop = stop or threading.Event()
        say = log or (lambda line: None)
        robot, cfg = self.robot, self.config
        cal, est_p = calibrated_odometry(
            robot, self.encoders, cfg.calibration_time, cfg.max_gyro_gap
        )
        say(f"gyro calibrated at rest: bias {est_p.gyro_bias:.5f} rad/s")
        c0 = (cal.encoders[-1].left, cal.encoders[-1].right) if cal.encoders else (0, 0)
        t0 = robot.now()
        est = init_estimate(*self.sc.config.robot.pose, t0, *c0)
        cov = PoseCovariance(self.noise)
        period = 1.0 / self.encoders.rate
        twist_cov = twist_covariance(self.noise, period)
        clock = self.clock
        wall0, mono0 = clock.time_ns(), clock.monotonic()

        def stamp(t: float) -> int:
            return wall0 + round((t - t0) * 1e9)

        prev_counts = c0
        sent = 0  # one odometry message per period: also the period's index
        n_max = None if self.opts.duration is None else round(self.opts.duration / period)
        while not stop.is_set() and (n_max is None or sent <= n_max):
            delay = mono0 + sent * period - clock.monotonic()
            if delay > 0:
                clock.sleep(delay)
            t = t0 + sent * period
            v, omega, t_recv = self.command.get()
            if clock.monotonic() - t_recv > self.opts.cmd_vel_timeout:
                v = omega = 0.0
            robot.send(*wheel_speeds(v, omega, robot.geometry))
            robot.wait_until(t)
            batch = robot.read()
            before = (est.x, est.y, est.theta)
            est = apply_batch(est, batch, est_p)
            cov.step(period, before, (est.x, est.y, est.theta))
            for s in batch.imu:
                self._publish_imu(stamp(s.t), s)
            self._publish_odometry(stamp(est.t_pose), est, before, (cov.ros, twist_cov), period)
            self._publish_joints(stamp(est.t_pose), est, prev_counts, period)
            prev_counts = (est.counts_left, est.counts_right)
            if self.truth_pub is not None:
                tr = robot.truth()
                self.truth_pub.publish(
                    self.msgs.odometry(
                        stamp(t), self.opts.base_frame, tr.x, tr.y, tr.theta, tr.v, 0.0, tr.omega
                    )
                )
            sent += 1
        robot.send(0.0, 0.0)
        return sent

    def _publish_imu(self, stamp: int, s: ImuSample) -> None:
        """One gyro and accelerometer sample (gravity on z when the accelerometer reads)."""
        a_z = STANDARD_GRAVITY if math.isfinite(s.accel_x) else math.nan
        gyro_var = self.noise.gyro_sigma**2
        self.imu_pub.publish(
            self.msgs.imu(stamp, s.gyro_z, s.accel_x, s.accel_y, a_z, gyro_variance=gyro_var)
        )

    def _publish_odometry(
        self,
        stamp: int,
        est: OdometryEstimate,
        before: tuple[float, float, float],
        covariance: tuple[Any, Any],
        period: float,
    ) -> None:
        """The odometry (twist from the pose's change over ``period``; ``covariance`` of
        the pose and the twist) and its transform."""
        heading = 0.5 * (before[2] + est.theta)
        ds = math.cos(heading) * (est.x - before[0]) + math.sin(heading) * (est.y - before[1])
        wz = (est.theta - before[2]) / period
        odom = self.msgs.odometry(
            stamp, self.opts.base_frame, est.x, est.y, est.theta, ds / period, 0.0, wz,
            covariance=covariance,
        )  # fmt: skip
        self.odom_pub.publish(odom)
        self.tf_pub.publish(self.msgs.transform(stamp, est.x, est.y, est.theta))

    def _publish_joints(
        self, stamp: int, est: OdometryEstimate, prev_counts: tuple[int, int], period: float
    ) -> None:
        """The wheels' positions and their speeds over the last ``period``."""
        rad = self.encoders.radians_per_count
        counts = (est.counts_left, est.counts_right)
        speeds = (
            (counts[0] - prev_counts[0]) * rad / period,
            (counts[1] - prev_counts[1]) * rad / period,
        )
        self.js_pub.publish(
            self.msgs.joint_state(stamp, (counts[0] * rad, counts[1] * rad), speeds)
        )
