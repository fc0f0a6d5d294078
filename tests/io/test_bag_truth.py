"""The bag tells the truth: averaged twists, the gyro as the sensor read it, covariances,
wheel angles; read back with rosbags and, independently, with the ``mcap`` reader."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from ringnav.drivers.runner import RunResult, run
from ringnav.estimation.covariance import twist_covariance
from ringnav.io.bag import write_run_bag
from ringnav.io.options import BagOptions
from ringnav.scenarios.build_robot import build_odometry_noise
from ringnav.scenarios.loader import load_scenario

pytest.importorskip("rosbags")
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore

STORE = get_typestore(Stores.ROS2_HUMBLE)


def read_rosbags(path: Path) -> dict[str, list[Any]]:
    out: dict[str, list[Any]] = {}
    with Reader(path) as reader:
        for conn, _, raw in reader.messages():
            out.setdefault(conn.topic, []).append(STORE.deserialize_cdr(raw, conn.msgtype))
    return out


def read_mcap(path: Path) -> tuple[dict[str, str], dict[str, list[Any]]]:
    """topic -> schema name and topic -> decoded messages, with the mcap reader only."""
    pytest.importorskip("mcap_ros2")
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    (file,) = path.glob("*.mcap")
    types: dict[str, str] = {}
    msgs: dict[str, list[Any]] = {}
    with file.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, _, decoded in reader.iter_decoded_messages():
            assert schema is not None
            types[channel.topic] = schema.name
            msgs.setdefault(channel.topic, []).append(decoded)
    return types, msgs


@pytest.fixture(scope="module")
def fig2(tmp_path_factory: pytest.TempPathFactory) -> tuple[RunResult, Path]:
    """Fig. 2 as the issue found it: 1 kHz, explicit sign, the default 100 Hz bag."""
    result = run(load_scenario("fig2", ["sim.t_final=8"]))
    path = tmp_path_factory.mktemp("fig2") / "bag"
    write_run_bag(result, path)
    return result, path


def on_ring_speed(msgs: list[Any], t: np.ndarray, after: float = 4.0) -> float:
    vx = np.array([m.twist.twist.linear.x for m in msgs])
    return float(np.mean(vx[t > after]))


def test_fig2_twist_is_the_speed_the_robot_had(fig2: tuple[RunResult, Path]) -> None:
    result, path = fig2
    sig = result.trajectory.signals
    t = np.asarray(sig["t"])[::10]
    bag = read_rosbags(path)
    gt = bag["/ground_truth/odom"]
    # the sign flips every sample; a 10-sample stride no longer picks one phase of it
    assert on_ring_speed(gt, t) == pytest.approx(2.0, abs=0.01)
    assert on_ring_speed(bag["/odom"], t) == pytest.approx(2.0, abs=0.01)
    # each message: the distance travelled until the next one, per second
    x = np.array([m.pose.pose.position.x for m in gt])
    y = np.array([m.pose.pose.position.y for m in gt])
    chord = np.hypot(np.diff(x), np.diff(y)) / 0.01
    vx = np.array([m.twist.twist.linear.x for m in gt])[:-1]
    late = t[:-1] > 1.0
    np.testing.assert_allclose(vx[late], chord[late], rtol=2e-3)
    # /cmd_vel: the mean command over the period, 2 m/s on the ring too
    v_cmd = np.array([m.linear.x for m in bag["/cmd_vel"]])
    assert float(np.mean(v_cmd[t > 4.0])) == pytest.approx(2.0, abs=0.02)
    # the single samples the old bag published were far off
    assert abs(float(np.mean(np.asarray(sig["v"])[::10][t > 4.0])) - 2.0) > 1.0


def test_fig2_mcap_reader_agrees(fig2: tuple[RunResult, Path]) -> None:
    result, path = fig2
    types, msgs = read_mcap(path)
    with Reader(path) as reader:
        assert types == {c.topic: c.msgtype for c in reader.connections}
    t = np.asarray(result.trajectory.signals["t"])[::10]
    assert on_ring_speed(msgs["/ground_truth/odom"], t) == pytest.approx(2.0, abs=0.01)
    ref = read_rosbags(path)
    for topic in ("/cmd_vel", "/imu"):
        assert len(msgs[topic]) == len(ref[topic])
    assert [m.linear.x for m in msgs["/cmd_vel"]] == [m.linear.x for m in ref["/cmd_vel"]]


@pytest.fixture(scope="module")
def robot(tmp_path_factory: pytest.TempPathFactory) -> tuple[RunResult, Path]:
    """exp6 on the kinematic replica (encoders, gyro, estimator, runtime), 4 s."""
    sc = load_scenario("exp6", ["plant.kind=kinematic", "sim.t_final=4"])
    result = run(sc)
    path = tmp_path_factory.mktemp("robot") / "bag"
    write_run_bag(result, path, BagOptions(cmd_vel_stamped=True))
    return result, path


def test_robot_imu_is_the_gyro(robot: tuple[RunResult, Path]) -> None:
    result, path = robot
    sig = result.trajectory.signals
    imu = read_rosbags(path)["/imu"]
    gyro = np.asarray(sig["gyro_z"])
    assert np.all(np.isfinite(gyro))  # 4 gyro samples per 20 ms period
    np.testing.assert_array_equal([m.angular_velocity.z for m in imu], gyro)
    # the sensor, not the truth: the calibrated bias (the runtime's estimate) is in it
    bias = result.trajectory.params["runtime.gyro_bias_estimate"]
    assert bias != 0.0
    np.testing.assert_allclose(gyro - bias, np.asarray(sig["omega_true"]), atol=0.05)
    assert np.max(np.abs(gyro - np.asarray(sig["omega_true"]))) > 0.5 * abs(bias)


def test_robot_odometry_covariance(robot: tuple[RunResult, Path]) -> None:
    result, path = robot
    odom = read_rosbags(path)["/odom"]
    pose = np.array([np.asarray(m.pose.covariance).reshape(6, 6) for m in odom])
    assert np.all(pose[0] == 0.0)  # the start pose is known
    for p in pose:
        np.testing.assert_allclose(p, p.T)
        assert np.all(np.linalg.eigvalsh(p) >= -1e-15)
    yaw = pose[:, 5, 5]
    assert np.all(np.diff(yaw) > 0)  # heading uncertainty only grows (gyro random walk, bias)
    assert pose[-1, 0, 0] + pose[-1, 1, 1] > 0
    assert np.all(pose[:, 2, 2] == 0.0)  # planar: z, roll, pitch fixed
    noise = build_odometry_noise(result.scenario)
    expected = twist_covariance(noise, 0.02)
    for m in odom:
        np.testing.assert_array_equal(m.twist.covariance, expected)
    # one count of a 0.066 m wheel at 1320 counts/rev, averaged over 20 ms
    q = 0.066 * 2 * math.pi / 1320
    assert expected[0] == pytest.approx(q**2 / 12 / 0.02**2)
    # the ground truth is exact and says nothing
    gt = read_rosbags(path)["/ground_truth/odom"]
    assert all(not np.any(m.pose.covariance) for m in gt)


def test_robot_joint_states_and_twist_stamped(robot: tuple[RunResult, Path]) -> None:
    result, path = robot
    sig = result.trajectory.signals
    bag = read_rosbags(path)
    js = bag["/joint_states"]
    pos = np.array([list(m.position) for m in js])
    np.testing.assert_array_equal(pos[:, 0], np.asarray(sig["wheel_pos_left"]))
    # encoder angles: whole counts; they follow the integrated true wheel speed
    counts = pos / (2 * math.pi / 1320)
    np.testing.assert_allclose(counts, np.round(counts), atol=1e-9)
    t = np.asarray(sig["t"])
    w = np.asarray(sig["wheel_speed_left"])
    integral = np.concatenate(([0.0], np.cumsum(0.5 * (w[1:] + w[:-1]) * np.diff(t))))
    # behind by at most one 10 ms encoder period at the 15 rad/s motor limit (0.15 rad),
    # give or take the trapezoid's error over 20 ms samples
    assert np.max(np.abs(w)) <= 15.0
    assert np.max(np.abs((pos[:, 0] - pos[0, 0]) - integral)) < 0.2
    assert pos[-1, 0] - pos[0, 0] == pytest.approx(integral[-1], rel=0.01)
    cmd = bag["/cmd_vel"]
    assert all(m.header.frame_id == "base_link" for m in cmd)
    np.testing.assert_array_equal([m.twist.linear.x for m in cmd], np.asarray(sig["v"]))
    types, msgs = read_mcap(path)
    assert types["/cmd_vel"] == "geometry_msgs/msg/TwistStamped"
    mc = [np.asarray(m.pose.covariance) for m in msgs["/odom"]]
    np.testing.assert_array_equal(mc, [np.asarray(m.pose.covariance) for m in bag["/odom"]])
    assert list(msgs["/joint_states"][5].position) == list(js[5].position)


def test_cli_twist_stamped_flag(tmp_path: Path) -> None:
    from ringnav.cli import main

    bag = tmp_path / "bag"
    argv = ["run", "fig2", "--set", "sim.t_final=0.2", "--out", str(tmp_path / "out")]
    assert main([*argv, "--no-figures", "--quiet", "--bag", str(bag), "--bag-twist-stamped"]) == 0
    with Reader(bag) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
    assert types["/cmd_vel"] == "geometry_msgs/msg/TwistStamped"
    cmd = read_rosbags(bag)["/cmd_vel"]
    assert all(m.header.frame_id == "base_link" for m in cmd)
