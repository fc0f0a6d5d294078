"""The node and the robot under generated message streams, in simulated time.

The property of the node (issue: "a robot node must never command NaN"): every
command it publishes is finite and within the velocity limits, changes by at
most the acceleration limits from the one before unless it is the watchdog's
exact zero, and is exactly zero whenever the newest valid odometry is older
than ``cmd_vel_timeout``: older by the time its data was measured, not by when
it arrived. The streams mix valid odometry (on time and late), NaN and
infinite fields, broken quaternions and covariances, wrong frames, unset
stamps, republished and alternating old estimates, far-future stamps and
silences.

The property of the robot: whatever arrives on ``/cmd_vel``, it never dies,
drives its wheels only at finite speeds within the limits, and stops them on a
bad command until a valid one arrives.

Both run the unchanged loops on :class:`fake_wire.FakeWire` (simulated time).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

fake_wire = pytest.importorskip("fake_wire")

from ringnav.io.messages import Messages  # noqa: E402
from ringnav.io.options import BagOptions  # noqa: E402
from ringnav.ros2.inputs import MAX_CLOCK_DRIFT  # noqa: E402
from ringnav.ros2.node import ControllerNode, NodeOptions  # noqa: E402
from ringnav.ros2.robot import RobotOptions, RobotServer  # noqa: E402
from ringnav.scenarios.build_robot import build_runtime_config  # noqa: E402
from ringnav.scenarios.loader import load_scenario  # noqa: E402

SC = load_scenario("exp6", ["plant.kind=kinematic"])
CFG = build_runtime_config(SC)
M = Messages(BagOptions())
LIN, ANG = CFG.limits.linear_x, CFG.limits.angular_z

POSE0 = (0.6, 0.0, math.pi / 2)
BAD_ODOM = ("nan_x", "inf_y", "nan_quat", "zero_quat", "long_quat", "bad_cov", "frame", "stamp0")
KINDS = ("good", "good", "good", "late", *BAD_ODOM, "replay", "alternate", "future", "silence")


@dataclass
class Sent:
    t_deliver: float
    t_true: float  # when the data it carries was measured


def _odometry(wire: Any, kind: str, t_stamp: float, pose: tuple[float, float, float]) -> Any:
    msg = M.odometry(0, "base_link", *pose, 0.2, 0.0, 0.1)
    msg.header.stamp = wire.stamp(t_stamp)
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    if kind == "nan_x":
        p.x = math.nan
    elif kind == "inf_y":
        p.y = -math.inf
    elif kind == "nan_quat":
        q.w = math.nan
    elif kind == "zero_quat":
        q.x = q.y = q.z = q.w = 0.0
    elif kind == "long_quat":
        q.w, q.z = 2.0 * q.w, 2.0 * q.z
    elif kind == "bad_cov":
        cov = np.zeros(36)
        cov[0] = -0.5
        msg.pose.covariance = cov
    elif kind == "frame":
        msg.header.frame_id = "map"
    elif kind == "stamp0":
        msg.header.stamp = type(msg.header.stamp)(sec=0, nanosec=0)
    return msg


events = st.lists(
    st.tuples(
        st.sampled_from(KINDS),
        st.floats(0.005, 0.25),  # the gap before it, s
        st.floats(0.1, 2.0),  # a late message's latency, or a silence's length, s
        st.tuples(st.floats(-3, 3), st.floats(-3, 3), st.floats(-math.pi, math.pi)),
    ),
    min_size=1,
    max_size=120,
)


def _schedule(
    wire: Any, stream: list[tuple[str, float, float, tuple[float, ...]]]
) -> tuple[list[Sent], float]:
    """Queue the stream's messages; the valid ones, with their data's time, and the end."""
    t = 0.01
    start = POSE0
    wire.deliver(t, "/odom", _odometry(wire, "good", t, start))  # on time: the latency floor
    valid = [Sent(t, t)]
    newest = (t, start)
    for kind, gap, extra, pose_ in stream:
        pose = (float(pose_[0]), float(pose_[1]), float(pose_[2]))
        t += gap
        if kind == "silence":
            t += extra
            continue
        if kind in ("good", "late", "future", *BAD_ODOM):
            t_true = t - extra if kind == "late" else t
            t_stamp = t_true + 100.0 if kind == "future" else t_true
            wire.deliver(t, "/odom", _odometry(wire, kind, t_stamp, pose))
            if kind not in BAD_ODOM:
                valid.append(Sent(t, t_true))
                if kind != "future" and t_true > newest[0]:
                    newest = (t_true, pose)
        else:  # a driver that republishes old estimates: the newest, or 1.5 s before it
            t_true = newest[0] - (1.5 if kind == "alternate" else 0.0)
            wire.deliver(t, "/odom", _odometry(wire, "good", t_true, newest[1]))
            valid.append(Sent(t, t_true))
    return valid, t


@settings(
    max_examples=60,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
@given(stream=events)
def test_the_node_commands_only_finite_limited_fresh_motion(
    stream: list[tuple[str, float, float, tuple[float, ...]]],
) -> None:
    wire = fake_wire.FakeWire()
    valid, end = _schedule(wire, stream)
    duration = end + 1.0
    node = ControllerNode(SC, wire, NodeOptions(duration=duration), clock=wire)
    summary = node.run()
    assert summary.status == "ok"
    commands = wire.sent["/cmd_vel"]
    assert len(commands) > duration / CFG.dt
    timeout, dt = CFG.cmd_vel_timeout, CFG.dt
    prev = (0.0, 0.0)
    for t, msg in commands:
        v, w = msg.twist.linear.x, msg.twist.angular.z
        assert math.isfinite(v)
        assert math.isfinite(w)
        assert abs(v) <= LIN.max_velocity
        assert abs(w) <= ANG.max_velocity
        moving = (v, w) != (0.0, 0.0)
        if moving:
            assert abs(v - prev[0]) <= LIN.max_acceleration * dt + 1e-9
            assert abs(w - prev[1]) <= ANG.max_acceleration * dt + 1e-9
            # the newest valid odometry that had arrived was measured within the timeout
            # (to the drift the rule allows a sender's clock)
            newest = max(s.t_true for s in valid if s.t_deliver <= t)
            assert t - newest <= timeout + MAX_CLOCK_DRIFT * t + 1e-6, (t, newest)
        prev = (v, w)
    assert commands[-1][1].twist.linear.x == 0.0  # the last command is zero
    bad = sum(kind in BAD_ODOM for kind, *_ in stream)
    assert node.inputs.total() == bad


BAD_CMD = (math.nan, math.inf, -math.inf, 1e300)
commands = st.lists(
    st.tuples(
        st.floats(0.002, 0.3),
        st.one_of(st.floats(-5, 5), st.sampled_from(BAD_CMD)),
        st.one_of(st.floats(-10, 10), st.sampled_from(BAD_CMD)),
        st.sampled_from(("base_link", "", "map")),
        st.booleans(),  # a NaN in a component the unicycle ignores (linear.y)
    ),
    max_size=60,
)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(stream=commands)
def test_the_robot_never_dies_and_stops_on_a_bad_command(
    stream: list[tuple[float, float, float, str, bool]],
) -> None:
    wire = fake_wire.FakeWire()
    server = RobotServer(SC, wire, RobotOptions(duration=3.0), clock=wire)
    sent: list[tuple[float, float, float]] = []
    send = server.robot.send

    def spy(left: float, right: float) -> None:
        sent.append((wire.t, left, right))
        send(left, right)

    server.robot.send = spy  # type: ignore[method-assign]
    t = 0.05  # the wire's clock starts with the loop (the calibration is robot time)
    bad_at: list[tuple[float, bool]] = []  # (delivery time, bad)
    for gap, v, w, frame, nan_y in stream:
        t += gap
        msg = M.T["geometry_msgs/msg/TwistStamped"](
            header=M.header(wire.time_ns(), frame), twist=M.twist(v, w, math.nan if nan_y else 0)
        )
        bad = frame == "map" or nan_y or not all(math.isfinite(c) and abs(c) < 1e6 for c in (v, w))
        wire.deliver(t, "/cmd_vel", msg)
        bad_at.append((t, bad))
    server.run()
    geometry = server.robot.geometry
    top = LIN.max_velocity + ANG.max_velocity * geometry.wheel_separation / 2
    top /= geometry.wheel_radius
    for t_send, left, right in sent:
        assert math.isfinite(left)
        assert math.isfinite(right)
        assert abs(left) <= top + 1e-9
        assert abs(right) <= top + 1e-9
        before = [bad for t_d, bad in bad_at if t_d <= t_send]
        if before and before[-1]:
            assert (left, right) == (0.0, 0.0), t_send
    assert server.inputs.total() == sum(bad for t_d, bad in bad_at if t_d <= 3.0)
    odom = wire.sent["/odom"]
    assert odom
    assert all(math.isfinite(m.pose.pose.position.x) for _, m in odom)


# -- the examples of the issue, one by one ----------------------------------------------------
def _odometry_stream(wire: Any, t1: float, corrupt: Any = None, stamp_of: Any = None) -> None:
    """Odometry at 50 Hz on a circle near the ring from 0.01 s to ``t1``."""
    for k in range(round((t1 - 0.01) * 50)):
        t = 0.01 + k / 50
        pose = (0.6 * math.cos(t), 0.6 * math.sin(t), t + math.pi / 2)
        msg = _odometry(wire, "good", t if stamp_of is None else stamp_of(t), pose)
        if corrupt is not None:
            corrupt(t, msg)
        wire.deliver(t, "/odom", msg)


def _run_node(wire: Any, duration: float) -> list[tuple[float, float, float]]:
    ControllerNode(SC, wire, NodeOptions(duration=duration), clock=wire).run()
    return [(t, m.twist.linear.x, m.twist.angular.z) for t, m in wire.sent["/cmd_vel"]]


@pytest.mark.parametrize("field", ["position", "quaternion"])
def test_nan_odometry_for_0_3_s_never_reaches_cmd_vel(field: str) -> None:
    """``pose.position.x = NaN`` (or a NaN quaternion) for 0.3 s published 15-16 NaN
    commands, and the next finite one skipped the acceleration limit (0.69 rad/s in one
    period, 0.16 allowed)."""
    wire = fake_wire.FakeWire()

    def corrupt(t: float, msg: Any) -> None:
        if 2.0 <= t < 2.3:
            if field == "position":
                msg.pose.pose.position.x = math.nan
            else:
                msg.pose.pose.orientation.w = math.nan

    _odometry_stream(wire, 4.0, corrupt)
    cmds = _run_node(wire, 4.0)
    assert all(math.isfinite(v) and math.isfinite(w) for _, v, w in cmds)
    # every step within the limit, but for the exact zero of the final stop
    steps = [abs(b[2] - a[2]) for a, b in itertools.pairwise(cmds) if b[1:] != (0.0, 0.0)]
    assert max(steps) <= ANG.max_acceleration * CFG.dt + 1e-9  # 0.16 rad/s at 50 Hz
    assert max(abs(w) for _, _, w in cmds) > 0.5  # it drove throughout


def test_alternating_old_stamps_stop_the_robot_within_the_timeout() -> None:
    """A driver republishing two old estimates, stamps A, A - 1.5 s, A, ..., kept the
    node commanding motion for seconds on odometry up to 3.5 s old."""
    wire = fake_wire.FakeWire()
    _odometry_stream(wire, 1.0)
    a = 0.99
    for k in range(200):  # 4 s of the two old estimates, alternating at 50 Hz
        t = 1.0 + k / 50
        wire.deliver(t, "/odom", _odometry(wire, "good", a - (1.5 if k % 2 else 0.0), POSE0))
    cmds = _run_node(wire, 5.0)
    moving = [t for t, v, w in cmds if (v, w) != (0.0, 0.0)]
    assert moving
    assert max(moving) <= a + CFG.cmd_vel_timeout + CFG.dt


def test_one_nan_command_does_not_kill_the_robot() -> None:
    """``ringnav ros2-robot`` given one NaN TwistStamped exited with ``ValueError: cannot
    convert float NaN to integer``."""
    wire = fake_wire.FakeWire()
    lines: list[str] = []
    server = RobotServer(SC, wire, RobotOptions(duration=2.0), clock=wire, report=lines.append)
    for k in range(100):
        v = math.nan if k == 40 else 0.3
        wire.deliver(0.02 * k, "/cmd_vel", M.command(wire.time_ns(), v, 0.5))
    assert server.run() > 150
    assert len(lines) == 1
    assert "non-finite" in lines[0]
    assert server.inputs.total() == 1
