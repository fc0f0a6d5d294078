"""The ROS 2 bag of a run, read back with rosbags and checked against the run's signals."""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from ringnav.core.angles import wrap
from ringnav.core.errors import ConfigError, MissingExtraError
from ringnav.drivers.runner import RunResult, run
from ringnav.io.bag import (
    BagOptions,
    publish_stride,
    stamps_ns,
    write_bag,
    write_run_bag,
)
from ringnav.io.options import DEFAULT_START_NS
from ringnav.references.ring import Ring
from ringnav.scenarios.loader import load_scenario

pytest.importorskip("rosbags")
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore

STORE = get_typestore(Stores.ROS2_HUMBLE)


def read_bag(path: Path) -> dict[str, list[tuple[int, Any]]]:
    """topic -> [(bag timestamp, deserialized message)] in time order."""
    out: dict[str, list[tuple[int, Any]]] = {}
    with Reader(path) as reader:
        for conn, stamp, raw in reader.messages():
            msg = STORE.deserialize_cdr(raw, conn.msgtype)
            out.setdefault(conn.topic, []).append((stamp, msg))
    return out


def ns(header: Any) -> int:
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def yaw(q: Any) -> float:
    assert q.x == 0.0
    assert q.y == 0.0
    return 2.0 * math.atan2(q.z, q.w)


@pytest.fixture(scope="module")
def disturbed() -> RunResult:
    """Fig. 3 (sinusoidal d1, d2) for 1 s at 1 kHz."""
    return run(load_scenario("fig3", ["sim.t_final=1.0"]))


@pytest.fixture(scope="module")
def bag(disturbed: RunResult, tmp_path_factory: pytest.TempPathFactory) -> dict[str, list]:
    path = tmp_path_factory.mktemp("bag") / "run"
    summary = write_run_bag(disturbed, path, BagOptions(rate=100.0))
    assert summary.stride == 10
    assert summary.rate == pytest.approx(100.0)
    assert (path / "metadata.yaml").is_file()
    assert [p.suffix for p in path.iterdir() if p.name != "metadata.yaml"] == [".mcap"]
    assert "storage_identifier: mcap" in (path / "metadata.yaml").read_text()
    assert (path / "run.mcap").read_bytes()[:8] == b"\x89MCAP0\r\n"
    with Reader(path) as reader:
        assert reader.message_count == summary.messages
        assert {c.topic: c.msgtype for c in reader.connections} == {
            "/ring": "nav_msgs/msg/Path",
            "/odom": "nav_msgs/msg/Odometry",
            "/tf": "tf2_msgs/msg/TFMessage",
            "/ground_truth/odom": "nav_msgs/msg/Odometry",
            "/reference/odom": "nav_msgs/msg/Odometry",
            "/cmd_vel": "geometry_msgs/msg/Twist",
            "/imu": "sensor_msgs/msg/Imu",
            "/tracking_error": "geometry_msgs/msg/Vector3Stamped",
        }
    return read_bag(path)


def published(result: RunResult, name: str, stride: int = 10) -> np.ndarray:
    return np.asarray(result.trajectory.signals[name])[::stride]


def window_mean(a: np.ndarray, stride: int = 10) -> np.ndarray:
    """Mean over each publish period [k, k + stride), at the published samples."""
    return np.array([np.mean(a[k : k + stride]) for k in range(0, a.size, stride)])


def signal(result: RunResult, name: str) -> np.ndarray:
    return np.asarray(result.trajectory.signals[name])


def test_counts_and_timestamps(disturbed: RunResult, bag: dict[str, list]) -> None:
    t = published(disturbed, "t")
    assert t.size == 101
    expected = (DEFAULT_START_NS + np.rint(t * 1e9).astype(np.int64)).tolist()
    for topic, messages in bag.items():
        if topic == "/ring":
            assert len(messages) == 1
            assert messages[0][0] == DEFAULT_START_NS
            continue
        assert [stamp for stamp, _ in messages] == expected, topic
        for stamp, msg in messages:
            header = getattr(msg, "header", None)
            if header is not None:
                assert ns(header) == stamp


def test_frames_follow_rep105(bag: dict[str, list]) -> None:
    for topic in ("/odom", "/ground_truth/odom"):
        for _, msg in bag[topic]:
            assert (msg.header.frame_id, msg.child_frame_id) == ("odom", "base_link")
    for _, msg in bag["/reference/odom"]:
        assert (msg.header.frame_id, msg.child_frame_id) == ("odom", "reference")
    for _, msg in bag["/tf"]:
        (tf,) = msg.transforms
        assert (tf.header.frame_id, tf.child_frame_id) == ("odom", "base_link")
    for _, msg in bag["/imu"]:
        assert msg.header.frame_id == "base_link"
    assert bag["/ring"][0][1].header.frame_id == "odom"


def test_ground_truth_pose_and_twist(disturbed: RunResult, bag: dict[str, list]) -> None:
    msgs = [m for _, m in bag["/ground_truth/odom"]]
    x = np.array([m.pose.pose.position.x for m in msgs])
    y = np.array([m.pose.pose.position.y for m in msgs])
    th = np.array([yaw(m.pose.pose.orientation) for m in msgs])
    np.testing.assert_array_equal(x, published(disturbed, "x"))
    np.testing.assert_array_equal(y, published(disturbed, "y"))
    np.testing.assert_allclose(wrap(th - published(disturbed, "theta")), 0.0, atol=1e-12)
    # unicycle (1)-(3): the body moves forward at v + d1 and turns at omega + d2
    vx = np.array([m.twist.twist.linear.x for m in msgs])
    vy = np.array([m.twist.twist.linear.y for m in msgs])
    wz = np.array([m.twist.twist.angular.z for m in msgs])
    # (averaged over each 10-sample publish period, as the pose moved over it)
    speed = window_mean(signal(disturbed, "v") + signal(disturbed, "d1"))
    turn = window_mean(signal(disturbed, "omega") + signal(disturbed, "d2"))
    np.testing.assert_allclose(vx[:-1], speed[:-1], rtol=1e-4, atol=2e-4)
    np.testing.assert_allclose(vy, 0.0, atol=1e-6)
    np.testing.assert_allclose(wz[:-1], turn[:-1], atol=2e-4)


def test_estimate_defaults_to_ground_truth(bag: dict[str, list]) -> None:
    for (_, est), (_, gt), (_, tf) in zip(
        bag["/odom"], bag["/ground_truth/odom"], bag["/tf"], strict=True
    ):
        assert est.pose.pose == gt.pose.pose
        assert est.twist.twist == gt.twist.twist
        (transform,) = tf.transforms
        assert transform.transform.translation.x == est.pose.pose.position.x
        assert transform.transform.rotation == est.pose.pose.orientation


def test_commands_reference_and_errors(disturbed: RunResult, bag: dict[str, list]) -> None:
    cmd = [m for _, m in bag["/cmd_vel"]]
    # the command held over each publish period, averaged
    np.testing.assert_allclose([m.linear.x for m in cmd], window_mean(signal(disturbed, "v")))
    np.testing.assert_allclose([m.angular.z for m in cmd], window_mean(signal(disturbed, "omega")))
    assert all(m.linear.y == m.linear.z == m.angular.x == m.angular.y == 0.0 for m in cmd)
    ref = [m for _, m in bag["/reference/odom"]]
    np.testing.assert_array_equal(
        [m.pose.pose.position.x for m in ref], published(disturbed, "x_r")
    )
    np.testing.assert_array_equal(
        [m.pose.pose.position.y for m in ref], published(disturbed, "y_r")
    )
    th_r = np.array([yaw(m.pose.pose.orientation) for m in ref])
    np.testing.assert_allclose(wrap(th_r - published(disturbed, "theta_r")), 0.0, atol=1e-12)
    np.testing.assert_array_equal(
        [m.twist.twist.linear.x for m in ref], published(disturbed, "v_r")
    )
    omega_r = [m.twist.twist.angular.z for m in ref]
    np.testing.assert_array_equal(omega_r, published(disturbed, "omega_r"))
    err = [m.vector for _, m in bag["/tracking_error"]]
    for name, axis in (("e1", "x"), ("e2", "y"), ("e3", "z")):
        np.testing.assert_array_equal([getattr(v, axis) for v in err], published(disturbed, name))


def test_imu_from_ground_truth(disturbed: RunResult, bag: dict[str, list]) -> None:
    imu = [m for _, m in bag["/imu"]]
    turn = window_mean(signal(disturbed, "omega") + signal(disturbed, "d2"))
    np.testing.assert_allclose([m.angular_velocity.z for m in imu][:-1], turn[:-1], atol=2e-4)
    assert all(m.orientation_covariance[0] == -1.0 for m in imu)  # no orientation estimate
    assert all(m.linear_acceleration.z == pytest.approx(9.80665) for m in imu)
    # lateral specific force of a unicycle: (v + d1) (omega + d2), on average over 10 ms
    speed = published(disturbed, "v") + published(disturbed, "d1")
    turn = published(disturbed, "omega") + published(disturbed, "d2")
    ay = np.array([m.linear_acceleration.y for m in imu])
    np.testing.assert_allclose(ay[:-1], (speed * turn)[:-1], rtol=0.05, atol=0.05)


def test_ring_path(disturbed: RunResult, bag: dict[str, list]) -> None:
    ring = disturbed.ring
    cx, cy, rho = ring.cx, ring.cy, ring.rho
    assert ring.direction == "cw"
    path = bag["/ring"][0][1]
    assert len(path.poses) == BagOptions().ring_points + 1
    p = np.array([(q.pose.position.x, q.pose.position.y) for q in path.poses])
    np.testing.assert_allclose(np.hypot(p[:, 0] - cx, p[:, 1] - cy), rho, rtol=1e-12)
    np.testing.assert_allclose(p[0], p[-1], atol=1e-12)
    # clockwise (fig3 circulates cw): the polar angle decreases, headings are tangent
    a = np.unwrap(np.arctan2(p[:, 1] - cy, p[:, 0] - cx))
    assert np.all(np.diff(a) < 0)
    headings = np.array([yaw(q.pose.orientation) for q in path.poses])
    np.testing.assert_allclose(wrap(headings - (a - np.pi / 2)), 0.0, atol=1e-9)


def test_optional_signals_are_published(disturbed: RunResult, tmp_path: Path) -> None:
    """Estimate, gyro, accelerometer and wheels from the other engine are used when present."""
    sig = dict(disturbed.trajectory.signals)
    n = sig["t"].size
    extra = {
        "x_hat": sig["x"] + 0.01,
        "y_hat": sig["y"] - 0.02,
        "theta_hat": sig["theta"] + 0.03,
        "gyro_z": np.linspace(-1.0, 1.0, n),
        "accel_x": np.full(n, 0.5),
        "accel_y": np.full(n, -0.25),
        "wheel_speed_left": np.full(n, 3.0),
        "wheel_speed_right": np.full(n, 4.0),
    }
    summary = write_bag({**sig, **extra}, tmp_path / "bag", options=BagOptions(rate=None))
    assert summary.stride == 1
    assert summary.sources["/odom"] == "estimate"
    assert summary.sources["/imu.angular_velocity"] == "gyro_z"
    msgs = read_bag(tmp_path / "bag")
    assert "/ring" not in msgs  # no ring given
    assert len(msgs["/odom"]) == n
    odom = [m for _, m in msgs["/odom"]]
    np.testing.assert_array_equal([m.pose.pose.position.x for m in odom], extra["x_hat"])
    np.testing.assert_array_equal([m.pose.pose.position.y for m in odom], extra["y_hat"])
    th = np.array([yaw(m.pose.pose.orientation) for m in odom])
    np.testing.assert_allclose(wrap(th - extra["theta_hat"]), 0.0, atol=1e-12)
    gt = [m for _, m in msgs["/ground_truth/odom"]]
    np.testing.assert_array_equal([m.pose.pose.position.x for m in gt], sig["x"])
    imu = [m for _, m in msgs["/imu"]]
    np.testing.assert_array_equal([m.angular_velocity.z for m in imu], extra["gyro_z"])
    assert {(m.linear_acceleration.x, m.linear_acceleration.y) for m in imu} == {(0.5, -0.25)}
    wheels = [m for _, m in msgs["/joint_states"]]
    assert len(wheels) == n
    assert list(wheels[0].name) == ["left_wheel_joint", "right_wheel_joint"]
    assert wheels[0].velocity.tolist() == [3.0, 4.0]
    # no encoder angles in the run: positions integrate the wheel speeds from 0
    t = sig["t"]
    np.testing.assert_allclose(
        [list(m.position) for m in wheels], np.column_stack([3.0 * t, 4.0 * t]), atol=1e-12
    )
    assert summary.sources["/joint_states.position"] == "integrated wheel speed"


def test_reference_only_run(tmp_path: Path) -> None:
    """A portrait run (Fig. 1) has only the reference: only its topics are written."""
    result = run(load_scenario("fig1", ["sim.t_final=0.5"]))
    summary = write_run_bag(result, tmp_path / "bag", BagOptions(rate=50.0))
    assert set(summary.counts) == {"/ring", "/reference/odom"}
    assert summary.counts["/reference/odom"] == 26


def test_rewrites_a_bag_but_refuses_other_folders(disturbed: RunResult, tmp_path: Path) -> None:
    path = tmp_path / "bag"
    write_run_bag(disturbed, path, BagOptions(rate=10.0))
    again = write_run_bag(disturbed, path, BagOptions(rate=20.0))
    assert again.counts["/cmd_vel"] == 21
    (tmp_path / "notes").mkdir()
    (tmp_path / "notes" / "keep.txt").write_text("mine")
    with pytest.raises(ConfigError, match="not a bag folder"):
        write_run_bag(disturbed, tmp_path / "notes")
    assert (tmp_path / "notes" / "keep.txt").read_text() == "mine"


def test_batch_and_empty_runs_are_refused(tmp_path: Path) -> None:
    t = np.arange(5) * 0.1
    with pytest.raises(ConfigError, match="single run"):
        write_bag({"t": t, "v": np.zeros((2, 5)), "omega": np.zeros((2, 5))}, tmp_path / "b")
    with pytest.raises(ConfigError, match="single run"):
        write_bag({"t": np.zeros(0)}, tmp_path / "b", ring=Ring(rho=1.0))
    with pytest.raises(ConfigError, match="no time signal"):
        write_bag({"x": np.zeros(3)}, tmp_path / "b")
    assert not (tmp_path / "b").exists()


def test_uncompressed_bag_reads_the_same(disturbed: RunResult, tmp_path: Path) -> None:
    a = write_run_bag(disturbed, tmp_path / "a", BagOptions(rate=50.0, compress=False))
    b = write_run_bag(disturbed, tmp_path / "b", BagOptions(rate=50.0))
    assert a.counts == b.counts
    ma, mb = read_bag(tmp_path / "a"), read_bag(tmp_path / "b")
    assert [m for _, m in ma["/cmd_vel"]] == [m for _, m in mb["/cmd_vel"]]
    size = {p: sum(f.stat().st_size for f in (tmp_path / p).iterdir()) for p in "ab"}
    assert size["b"] < size["a"]


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"rate": 0.0}, "rate"),
        ({"rate": -5.0}, "rate"),
        ({"rate": float("nan")}, "rate"),
        ({"start_ns": 0}, "start_ns"),
        ({"start_ns": 1.5}, "start_ns"),
        ({"ring_points": 2}, "ring_points"),
        ({"odom_frame": ""}, "odom_frame"),
    ],
)
def test_options_are_validated(kwargs: dict[str, Any], field: str) -> None:
    with pytest.raises(ConfigError, match=field):
        BagOptions(**kwargs)


def test_stride_and_stamps() -> None:
    t = np.arange(1001) * 1e-3
    assert publish_stride(t, 100.0) == 10
    assert publish_stride(t, 30.0) == 33
    assert publish_stride(t, 5000.0) == 1
    assert publish_stride(t, None) == 1
    assert stamps_ns(np.array([0.0, 0.001, 20.0]), 7).tolist() == [7, 1_000_007, 20_000_000_007]


def test_missing_extra_names_it(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    for name in [m for m in sys.modules if m == "rosbags" or m.startswith("rosbags.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "rosbags", None)
    with pytest.raises(MissingExtraError, match=r"pip install 'ringnav\[ros\]'"):
        write_bag({"t": np.arange(3.0)}, tmp_path / "bag")
    assert not (tmp_path / "bag").exists()


def test_same_run_same_bytes_and_unknown_signals_ignored(
    disturbed: RunResult, tmp_path: Path
) -> None:
    sig = dict(disturbed.trajectory.signals)
    write_bag(sig, tmp_path / "a" / "run", options=BagOptions(rate=50.0))
    other = {**sig, "motor_currents": np.zeros((sig["t"].size, 2))}  # not a bag signal
    write_bag(other, tmp_path / "b" / "run", options=BagOptions(rate=50.0))
    for name in ("run.mcap", "metadata.yaml"):
        a, b = (tmp_path / d / "run" / name for d in "ab")
        assert a.read_bytes() == b.read_bytes(), name
