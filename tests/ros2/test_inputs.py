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
    frames = ("", "base_link")
    assert check_command(cmd, frames) is None
    cmd.header.frame_id = "map"
    assert kind(check_command(cmd, frames)) == "frame"
    cmd.header.frame_id = "teleop_twist_joy"  # what teleop_twist_joy stamps
    assert check_command(cmd, (*frames, "teleop_twist_joy")) is None  # --cmd-vel-frame
    twist = M.twist(math.nan, 0.0)
    assert kind(check_command(twist, frames)) == "non-finite"


def test_covariances_real_drivers_publish() -> None:
    """Found by review: an entry near the largest double made the eigenvalue solver raise
    (the callback, and with it the transport's thread, died); a float32-rounded
    rank-deficient covariance was dropped as not PSD."""
    huge = np.zeros(36)
    huge[1] = huge[6] = 8.988e307  # symmetric, entries past half of DBL_MAX
    huge[0] = huge[7] = 1.7976931348623157e308
    assert kind(check_odometry(odom(pose__covariance=huge), "odom", "base_link")) in (
        None,
        "covariance",
    )
    unknown = np.diag([1e-3, 1e-3, 1.7976931348623157e308, 1e308, 1e308, 1e-2]).ravel()
    assert check_odometry(odom(pose__covariance=unknown), "odom", "base_link") is None
    rng = np.random.default_rng(0)
    for _ in range(200):  # rank 2, computed in float32
        a = rng.normal(size=(6, 2)).astype(np.float32)
        c = (a @ a.T).astype(np.float32).astype(np.float64)
        assert check_odometry(odom(pose__covariance=c.ravel()), "odom", "base_link") is None


def test_frames_with_a_leading_slash_and_malformed_messages() -> None:
    from ringnav.ros2.inputs import guarded

    assert check_odometry(odom(header__frame_id="/odom"), "odom", "base_link") is None
    assert kind(check_odometry(odom(child_frame_id=""), "odom", "base_link")) == "frame"
    assert kind(check_odometry(odom(header__stamp__sec=-5), "odom", "base_link")) == "stamp"
    broken = odom()
    del broken.pose.pose.position.x  # no such field: a message of another shape
    why = guarded(lambda: check_odometry(broken, "odom", "base_link"))
    assert kind(why) == "malformed"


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


def test_two_early_stamps_do_not_make_every_later_message_look_old() -> None:
    """Found by review: two stamps 0.4 s ahead each lowered the floor, so that on-time
    data looked 0.8 s old for about 600 s."""
    f = Freshness(TIMEOUT)
    stream(f, 0.0, 1.0, 50, lambda t: round(t * S))
    for k in range(2):
        t = 1.0 + k / 50
        f.offer(round((t + 0.4) * S), t, POSE)
    stream(f, 1.04, 2.0, 50, lambda t: round(t * S))
    assert f.age(2.0) < 0.03


def test_a_silence_does_not_excuse_late_data() -> None:
    """Found by review: after a silence of S, data up to timeout + 5e-4 S old counted as
    fresh (the floor loosened through the silence)."""
    f = Freshness(TIMEOUT)
    stream(f, 0.0, 2.0, 50, lambda t: round(t * S))
    stream(f, 302.0, 303.0, 50, lambda t: round((t - 0.6) * S))  # 0.6 s late after 300 s
    assert f.age(303.0) > TIMEOUT


def test_a_fast_forward_replay_of_an_old_bag_is_no_new_epoch() -> None:
    """Found by review: a bag recorded an hour earlier, played at 10x, was taken as a
    restarted clock (its floor kept falling, so it looked paced)."""
    f = Freshness(TIMEOUT)
    stream(f, 0.0, 3.0, 50, lambda t: round((t + 5000.0) * S))
    stream(f, 4.0, 8.0, 50, lambda t: round((5000.0 - 3600.0 + 10.0 * (t - 4.0)) * S))
    assert f.age(8.0) > 4.9


@pytest.mark.parametrize(("ppm", "fresh"), [(-400, True), (400, True), (-2000, False)])
def test_a_drifting_sender_clock(ppm: int, fresh: bool) -> None:
    """A sender clock slower than ours by up to 500 ppm stays fresh for hours; beyond that
    the watchdog stops (conservative). A faster one always stays fresh."""
    f = Freshness(TIMEOUT)
    rate = 1 + ppm * 1e-6
    stream(f, 0.0, 7200.0, 1, lambda t: round(t * rate * S))
    assert (f.age(7199.0) <= TIMEOUT) is fresh
