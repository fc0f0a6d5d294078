"""``ringnav ros2 SCENARIO``: the ring controller as a live ROS 2 node.

The node runs the runtime's :class:`~ringnav.runtime.loop.ControlCore` (the same
reference, law, diff_drive limits and ``cmd_vel_timeout`` watchdog as
``ringnav run`` on the robot replica) at the scenario's control rate
(``sim.dt``, wall clock), on the poses of ``nav_msgs/Odometry`` instead of the
replica's on-board estimate.

Every period it publishes

* the command on ``/cmd_vel``: ``geometry_msgs/TwistStamped`` in ``base_link``
  (what diff_drive_controller accepts since Jazzy), or ``Twist``;
* the reference: its pose (``geometry_msgs/PoseStamped``) and its recent track as
  a rolling ``nav_msgs/Path`` (the last ``path_seconds``), in ``odom``;
* the tracking errors (22) the law saw (``geometry_msgs/Vector3Stamped``, base_link);
* ``diagnostic_msgs/DiagnosticArray`` on ``/diagnostics`` once a second and at
  every watchdog or limit event (status names ``ringnav: watchdog``,
  ``ringnav: limits``).

Safety: until the first odometry arrives, and whenever the newest one is older
than ``cmd_vel_timeout`` (receive time on this machine), the command is exactly
zero: the node never commands motion without fresh odometry (the robot's own
controller brakes within its acceleration limits). No odometry within
``odom_wait`` seconds of the start ends the node with one line. The reference
starts when the first odometry arrives.
"""

from __future__ import annotations

import contextlib
import math
import threading
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from ringnav.core.errors import ConfigError, require_fields
from ringnav.ros2.contract import DEFAULT_QOS, Qos
from ringnav.ros2.end import EndOptions, RosEnd
from ringnav.ros2.inputs import (
    MAX_CLOCK_DRIFT,
    Freshness,
    InputCounts,
    check_imu,
    check_odometry,
    guarded,
    odometry_pose,
    stamp_ns,
)
from ringnav.runtime.loop import ControlCore, Step
from ringnav.scenarios.build import build_controller, build_reference, reference_start

#: Diagnostic levels of diagnostic_msgs/DiagnosticStatus.
OK, WARN, ERROR = 0, 1, 2


@dataclass(frozen=True, slots=True, kw_only=True)
class NodeOptions(EndOptions):
    """Topics, frames, QoS and timing of the node; ROS-like defaults (REP-105 frames)."""

    imu_topic: str | None = None
    reference_pose_topic: str = "/reference/pose"
    reference_path_topic: str = "/reference/path"
    tracking_error_topic: str = "/tracking_error"
    diagnostics_topic: str = "/diagnostics"
    odom_qos: Qos = DEFAULT_QOS
    path_seconds: float = 5.0
    odom_wait: float = 10.0
    max_clock_drift: float = MAX_CLOCK_DRIFT

    def __post_init__(self) -> None:
        EndOptions.__post_init__(self)
        require_fields(self, positive=("path_seconds", "odom_wait"))
        if not 0.0 <= self.max_clock_drift <= 0.5:
            raise ConfigError(
                "max_clock_drift",
                f"must be a rate in [0, 0.5] s/s (how fast the odometry's clock may fall "
                f"behind this machine's), got {self.max_clock_drift!r}",
            )


@dataclass
class NodeSummary:
    """What a node session did: periods run, commands sent, watchdog events, and
    periods skipped because the machine stalled for longer than a period."""

    periods: int = 0
    commands: int = 0
    odometry: int = 0
    events: list[tuple[float, str]] = field(default_factory=list)
    status: str = "ok"
    skipped: int = 0


class _Latest:
    """The newest valid odometry and its freshness, shared with the transport's threads.

    Every message is checked first (:func:`~ringnav.ros2.inputs.check_odometry`):
    a bad one is dropped and counted, and never becomes the pose. Freshness is
    :class:`~ringnav.ros2.inputs.Freshness`: the receive time and the stamp
    together, so that no sequence of old stamps keeps the watchdog quiet.
    """

    def __init__(
        self,
        timeout: float,
        *,
        max_drift: float = MAX_CLOCK_DRIFT,
        odom_frame: str = "odom",
        base_frame: str = "base_link",
        odom_topic: str = "/odom",
        imu_topic: str = "/imu",
        counts: InputCounts | None = None,
    ) -> None:
        self.lock = threading.Lock()
        self.fresh = Freshness(timeout, max_drift)
        self.frames = (odom_frame, base_frame)
        self.topics = (odom_topic, imu_topic)
        self.counts = counts if counts is not None else InputCounts()
        self.count = 0
        self.imu_count = 0

    def odom(self, msg: Any, t_recv: float) -> None:
        why = guarded(lambda: check_odometry(msg, *self.frames))
        if why is not None:
            self.counts.drop(self.topics[0], "nav_msgs/msg/Odometry", why)
            return
        pose = odometry_pose(msg)
        with self.lock:
            self.fresh.offer(stamp_ns(msg.header), t_recv, pose)
            self.count += 1

    def imu(self, msg: Any, t_recv: float) -> None:
        why = guarded(lambda: check_imu(msg))
        if why is not None:
            self.counts.drop(self.topics[1], "sensor_msgs/msg/Imu", why)
            return
        with self.lock:
            self.imu_count += 1

    def get(self, now: float) -> tuple[tuple[float, float, float] | None, float, int]:
        """The newest valid pose, its age at ``now`` (s) and the valid messages so far."""
        with self.lock:
            return self.fresh.pose, self.fresh.age(now), self.count

    def imu_received(self) -> int:
        with self.lock:
            return self.imu_count


class ControllerNode(RosEnd[NodeOptions]):
    """The live node: its publishers and subscriptions on a ROS 2 session (Zenoh or rclpy)."""

    def _open(self, options: NodeOptions) -> None:
        session = self.session
        q = options.qos
        self.cmd = session.publisher(options.cmd_vel_topic, options.cmd_vel_type, q)
        self.pose_pub = session.publisher(
            options.reference_pose_topic, "geometry_msgs/msg/PoseStamped", q
        )
        self.path_pub = session.publisher(options.reference_path_topic, "nav_msgs/msg/Path", q)
        self.err_pub = session.publisher(
            options.tracking_error_topic, "geometry_msgs/msg/Vector3Stamped", q
        )
        self.diag_pub = session.publisher(
            options.diagnostics_topic, "diagnostic_msgs/msg/DiagnosticArray", q
        )
        self.latest = _Latest(
            self.config.cmd_vel_timeout,
            max_drift=options.max_clock_drift,
            odom_frame=options.odom_frame,
            base_frame=options.base_frame,
            odom_topic=options.odom_topic,
            imu_topic=options.imu_topic or "/imu",
            counts=self.inputs,
        )
        session.subscribe(
            options.odom_topic, "nav_msgs/msg/Odometry", self.latest.odom, options.odom_qos
        )
        if options.imu_topic is not None:
            session.subscribe(
                options.imu_topic, "sensor_msgs/msg/Imu", self.latest.imu, options.odom_qos
            )
        self._path: deque[Any] = deque(maxlen=max(2, round(options.path_seconds / self.config.dt)))

    # -- messages ---------------------------------------------------------------------------
    def send(self, stamp: int, v: float, omega: float) -> None:
        if not (math.isfinite(v) and math.isfinite(omega)):  # never on the wire (ControlCore
            v = omega = 0.0  # keeps its commands finite; this is the last line of defence)
        m = self.msgs
        if self.opts.cmd_vel_stamped:
            msg = m.T["geometry_msgs/msg/TwistStamped"](
                header=m.header(stamp, self.opts.base_frame), twist=m.twist(v, omega)
            )
        else:
            msg = m.twist(v, omega)
        self.cmd.publish(msg)

    def diagnostics(self, stamp: int, statuses: list[tuple[int, str, str, dict[str, str]]]) -> None:
        T = self.msgs.T
        out = [
            T["diagnostic_msgs/msg/DiagnosticStatus"](
                level=level,
                name=name,
                message=message,
                hardware_id=self.session.identity.node,
                values=[
                    T["diagnostic_msgs/msg/KeyValue"](key=k, value=v) for k, v in values.items()
                ],
            )
            for level, name, message, values in statuses
        ]
        header = self.msgs.header(stamp, "")
        self.diag_pub.publish(T["diagnostic_msgs/msg/DiagnosticArray"](header=header, status=out))

    def publish_reference(self, stamp: int, step: Step) -> None:
        m, T = self.msgs, self.msgs.T
        sig = step.reference
        pose = T["geometry_msgs/msg/PoseStamped"](
            header=m.header(stamp, self.opts.odom_frame),
            pose=m.pose(float(sig.x_r), float(sig.y_r), step.theta_r),
        )
        self.pose_pub.publish(pose)
        self._path.append(pose)
        self.path_pub.publish(
            T["nav_msgs/msg/Path"](
                header=m.header(stamp, self.opts.odom_frame), poses=list(self._path)
            )
        )
        e = step.errors
        self.err_pub.publish(m.vector3(stamp, float(e[0]), float(e[1]), float(e[2])))

    # -- the loop ---------------------------------------------------------------------------
    def wait_for_odometry(
        self, stop: threading.Event, stamp_of: Callable[[], int]
    ) -> tuple[float, float, float] | None:
        """Publish zero commands until the first odometry (None if stopped before);
        raise after ``odom_wait`` s."""
        dt = self.config.dt
        clock = self.clock
        deadline = clock.monotonic() + self.opts.odom_wait
        while not stop.is_set():
            pose, _, _ = self.latest.get(clock.monotonic())
            if pose is not None:
                return pose
            if clock.monotonic() > deadline:
                raise ConfigError(
                    "ros2.odom",
                    f"no nav_msgs/msg/Odometry on {self.opts.odom_topic} within "
                    f"{self.opts.odom_wait:g} s (is the robot publishing it? "
                    "`ros2 topic list` on the robot's side should show it)",
                )
            self.send(stamp_of(), 0.0, 0.0)
            clock.sleep(dt)
        return None

    def run(
        self, stop: threading.Event | None = None, log: Callable[[str], None] | None = None
    ) -> NodeSummary:
        """Run until ``duration`` (or ``stop`` is set); the last command sent is zero."""
        stop = stop or threading.Event()
        say = log or (lambda line: None)
        summary = NodeSummary()
        clock = self.clock
        wall0 = clock.time_ns()
        mono0 = clock.monotonic()

        def stamp_of(mono: float | None = None) -> int:
            return wall0 + round(((clock.monotonic() if mono is None else mono) - mono0) * 1e9)

        try:
            pose0 = self.wait_for_odometry(stop, stamp_of)
            if pose0 is None:
                return summary
            say(
                f"odometry on {self.opts.odom_topic}: starting at x={pose0[0]:.3f} y={pose0[1]:.3f}"
            )
            self._loop(pose0, stop, stamp_of, summary, say)
        finally:
            with contextlib.suppress(Exception):  # the session may be gone already
                self.send(stamp_of(), 0.0, 0.0)
        return summary

    def _loop(
        self,
        pose0: tuple[float, float, float],
        stop: threading.Event,
        stamp_of: Callable[..., int],
        summary: NodeSummary,
        say: Callable[[str], None],
    ) -> None:
        cfg = self.config
        dt = cfg.dt
        reference = build_reference(self.sc)
        core = ControlCore(
            reference,
            reference_start(self.sc, reference, pose0[:2]),
            build_controller(self.sc),
            cfg,
            hard_stop=True,
        )
        n_max = None if self.opts.duration is None else round(self.opts.duration / dt)
        clock = self.clock
        start = clock.monotonic()
        limited_prev = False
        dropped_prev = 0
        next_diag = 0.0
        k = 0
        while not stop.is_set() and (n_max is None or k <= n_max):
            delay = start + k * dt - clock.monotonic()
            if delay > 0:
                clock.sleep(delay)
            now = clock.monotonic()
            # More than a period late (a stall of this machine): skip the periods that
            # passed, the reference moving on through them, instead of a burst of commands.
            while start + (k + 1) * dt <= now and (n_max is None or k < n_max):
                core.advance(k * dt)
                k += 1
                summary.skipped += 1
            pose, age, count = self.latest.get(now)
            assert pose is not None
            t = k * dt
            step = core.command(t, pose, age)
            stamp = stamp_of(now)
            if step is None:
                self.send(stamp, 0.0, 0.0)
                summary.status = "diverged"
                say(f"t={t:.2f} s: the reference ran away (non-finite or beyond 1e6 m); stopping")
                return
            self.send(stamp, step.v, step.omega)
            summary.commands += 1
            self.publish_reference(stamp, step)
            events = core.events[len(summary.events) :]
            for ev in events:
                summary.events.append((ev.t, ev.kind))
                say(f"t={ev.t:.2f} s: {ev.kind.replace('_', ' ')}")
            limited, dropped = step.limited, self.inputs.total()
            if events or limited != limited_prev or dropped != dropped_prev or t >= next_diag:
                self.diagnostics(stamp, self._statuses(step, age, count))
                next_diag = t + 1.0
            limited_prev, dropped_prev = limited, dropped
            summary.odometry = count
            summary.periods = k + 1
            core.advance(t)
            k += 1

    def _statuses(
        self, step: Step, age: float, count: int
    ) -> list[tuple[int, str, str, dict[str, str]]]:
        cfg = self.config
        watchdog = (
            (ERROR, "odometry stale: commanding zero") if step.stale else (OK, "odometry fresh")
        )
        limits = (WARN, "command limited") if step.limited else (OK, "within limits")
        watch = {
            "odometry_age_s": f"{age:.3f}",
            "cmd_vel_timeout_s": f"{cfg.cmd_vel_timeout:g}",
            "odometry_received": str(count),
        }
        if self.opts.imu_topic is not None:
            watch["imu_received"] = str(self.latest.imu_received())
        dropped = self.inputs.values()
        inputs = (
            (WARN, f"{self.inputs.total()} input message(s) dropped")
            if dropped
            else (OK, "all inputs valid")
        )
        return [
            (inputs[0], "ringnav: inputs", inputs[1], dropped),
            (
                watchdog[0],
                "ringnav: watchdog",
                watchdog[1],
                watch,
            ),
            (
                limits[0],
                "ringnav: limits",
                limits[1],
                {
                    "target_v": f"{step.target[0]:.4f}",
                    "target_omega": f"{step.target[1]:.4f}",
                    "v": f"{step.v:.4f}",
                    "omega": f"{step.omega:.4f}",
                },
            ),
        ]
