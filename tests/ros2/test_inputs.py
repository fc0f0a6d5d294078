"""The wire checks and the freshness rule (ringnav.ros2.inputs), message by message."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

pytest.importorskip("rosbags")

from ringnav.io.messages import Messages
from ringnav.io.options import BagOptions
from ringnav.ros2.inputs import (
    EPOCH_MESSAGES,
    Freshness,
    InputCounts,
    check_command,
    check_imu,
    check_odometry,
)

M = Messages(BagOptions())
S = 1_000_000_000  # ns per s
POSE = (1.0, 2.0, 0.5)


def odom(stamp: int = 5 * S, **changes: Any) -> Any:
    msg = M.odometry(stamp, "base_link", 1.0, 2.0, 0.5, 0.3, 0.0, 0.1)
    for path, value in changes.items():
        *parents, leaf = path.split("__")
        obj = msg
        for p in parents:
            obj = getattr(obj, p)
        setattr(obj, leaf, value)
    return msg


def kind(why: Any) -> str | None:
    return None if why is None else why.kind


def test_a_valid_odometry_passes() -> None:
    assert check_odometry(odom(), "odom", "base_link") is None


@pytest.mark.parametrize(
    ("changes", "expected"),
    [
        ({"pose__pose__position__x": math.nan}, "non-finite"),
        ({"pose__pose__position__y": math.inf}, "non-finite"),
        ({"pose__pose__position__x": 1e300}, "non-finite"),
        ({"pose__pose__orientation__w": math.nan}, "non-finite"),
        ({"twist__twist__linear__x": -math.inf}, "non-finite"),
        ({"pose__pose__orientation__w": 0.0, "pose__pose__orientation__z": 0.0}, "quaternion"),
        ({"pose__pose__orientation__w": 2.0}, "quaternion"),
        ({"header__frame_id": "map"}, "frame"),
        ({"child_frame_id": "imu_link"}, "frame"),
    ],
)
def test_each_bad_odometry_is_named(changes: dict[str, Any], expected: str) -> None:
    assert kind(check_odometry(odom(**changes), "odom", "base_link")) == expected


def test_bad_covariances_and_stamps() -> None:
    neg = np.zeros(36)
    neg[0] = -1.0
    assert kind(check_odometry(odom(pose__covariance=neg), "odom", "base_link")) == "covariance"
    asym = np.zeros(36)
    asym[1] = 1.0  # (0, 1) without (1, 0)
    assert kind(check_odometry(odom(pose__covariance=asym), "odom", "base_link")) == "covariance"
    nan = np.zeros(36)
    nan[7] = math.nan
    assert kind(check_odometry(odom(twist__covariance=nan), "odom", "base_link")) == "covariance"
    ok = np.diag([1e-4, 1e-4, 1e6, 1e6, 1e6, 1e-3]).ravel()
    assert check_odometry(odom(pose__covariance=ok), "odom", "base_link") is None
    assert kind(check_odometry(odom(0), "odom", "base_link")) == "stamp"


def test_imu_and_commands() -> None:
    imu = M.imu(5 * S, 0.2, math.nan, math.nan, math.nan, gyro_variance=1e-6)
    assert check_imu(imu) is None  # the absent acceleration (-1 covariance) is not checked
    imu.angular_velocity.z = math.nan
    assert kind(check_imu(imu)) == "non-finite"
    cmd = M.T["geometry_msgs/msg/TwistStamped"](header=M.header(5 * S, ""), twist=M.twist(1, 2))
    assert check_command(cmd, "base_link") is None
    cmd.header.frame_id = "map"
    assert kind(check_command(cmd, "base_link")) == "frame"
    twist = M.twist(math.nan, 0.0)
    assert kind(check_command(twist, "base_link")) == "non-finite"


def test_counts_report_each_kind_once() -> None:
    lines: list[str] = []
    counts = InputCounts(lines.append)
    for _ in range(3):
        counts.drop("/odom", "nav_msgs/msg/Odometry", check_odometry(odom(0), "odom", "base_link"))  # type: ignore[arg-type]
    counts.drop(
        "/odom",
        "nav_msgs/msg/Odometry",
        check_odometry(odom(pose__pose__position__x=math.nan), "odom", "base_link"),  # type: ignore[arg-type]
    )
    assert len(lines) == 2
    assert "stamp" in lines[0]
    assert "pose.position.x = nan" in lines[1]
    assert counts.values() == {"dropped /odom non-finite": "1", "dropped /odom stamp": "3"}
    assert counts.total() == 4


# -- freshness ------------------------------------------------------------------------------
TIMEOUT = 0.5


def stream(f: Freshness, t0: float, t1: float, rate: float, stamp_of: Any) -> None:
    for k in range(round((t1 - t0) * rate)):
        t = t0 + k / rate
        f.offer(stamp_of(t), t, POSE)


def test_republished_and_alternating_stamps_never_count() -> None:
    f = Freshness(TIMEOUT)

    def live(t: float) -> int:  # stamps on another clock
        return round((t + 100.0) * S)

    stream(f, 0.0, 1.0, 50, live)
    assert f.age(1.0) < 0.03
    a = live(0.98)
    # the driver: two old estimates, A and A - 1.5 s, alternating, for 5 s
    for k in range(250):
        f.offer(a if k % 2 else a - 3 * S // 2, 1.0 + k / 50, POSE)
        assert f.age(1.0 + k / 50) <= TIMEOUT or 1.0 + k / 50 - 0.98 > TIMEOUT
    assert f.age(6.0) > 4.9
    # the same at one message a second (each old stamp arrives after a long silence)
    for k in range(20):
        f.offer(a if k % 2 else a - 3 * S // 2, 6.0 + k, POSE)
    assert f.age(26.0) > 24.9


def test_a_backlog_after_a_stall_is_as_old_as_its_stamps() -> None:
    f = Freshness(TIMEOUT)
    stream(f, 0.0, 1.0, 50, lambda t: round(t * S))
    # the link stalls: the estimates of 1-2 s arrive at 3 s, within 0.05 s: fresh receipt,
    # old stamps
    for k in range(50):
        f.offer(round((1.0 + k / 50) * S), 3.0 + k / 1000, POSE)
    assert f.age(3.1) > 1.0
    stream(f, 3.1, 4.0, 50, lambda t: round(t * S))  # delivered on time again
    assert f.age(4.0) < 0.03


def test_a_restarted_sender_clock_resumes_after_a_paced_epoch() -> None:
    f = Freshness(TIMEOUT)
    stream(f, 0.0, 1.0, 50, lambda t: round((t + 1000.0) * S))

    # the simulation restarts: its clock starts again near 0
    def restart(t: float) -> int:
        return round((t - 2.0 + 0.001) * S)

    t = 2.0
    while f.age(t) > TIMEOUT:
        f.offer(restart(t), t, (0.0, 0.0, 0.0))
        t += 0.02
        assert t < 3.0, "the restarted stream was never accepted"
    assert t - 2.0 >= TIMEOUT
    assert f.pose == (0.0, 0.0, 0.0)
    assert round((t - 2.0) / 0.02) >= EPOCH_MESSAGES


def test_one_far_future_stamp_does_not_wedge_the_watchdog() -> None:
    f = Freshness(TIMEOUT)
    stream(f, 0.0, 1.0, 50, lambda t: round(t * S))
    f.offer(round(1e9 * S), 1.0, (9.0, 9.0, 0.0))  # garbage stamp, 31 years ahead
    assert f.pose == POSE  # it does not act
    stream(f, 1.0, 2.0, 50, lambda t: round(t * S))
    assert f.age(2.0) < 0.03


@pytest.mark.parametrize(("ppm", "fresh"), [(-400, True), (400, True), (-2000, False)])
def test_a_drifting_sender_clock(ppm: int, fresh: bool) -> None:
    """A sender clock slower than ours by up to 500 ppm stays fresh for hours; beyond that
    the watchdog stops (conservative). A faster one always stays fresh."""
    f = Freshness(TIMEOUT)
    rate = 1 + ppm * 1e-6
    stream(f, 0.0, 7200.0, 1, lambda t: round(t * rate * S))
    assert (f.age(7199.0) <= TIMEOUT) is fresh
