"""Node and robot in one process (two Zenoh sessions), plain ``Twist`` on /cmd_vel:
every topic each side promises, with its frames, covariances and rates."""

from __future__ import annotations

import threading
import time
from collections import defaultdict
from typing import Any

import numpy as np
import pytest
from zenoh_loopback import endpoint, free_port

from ringnav.ros2.node import ControllerNode, NodeOptions
from ringnav.ros2.robot import RobotOptions, RobotServer
from ringnav.ros2.transport import Ros2Session, TransportConfig
from ringnav.scenarios.loader import load_scenario

TOPICS = {
    "/cmd_vel": "geometry_msgs/msg/Twist",
    "/odom": "nav_msgs/msg/Odometry",
    "/imu": "sensor_msgs/msg/Imu",
    "/joint_states": "sensor_msgs/msg/JointState",
    "/tf": "tf2_msgs/msg/TFMessage",
    "/reference/path": "nav_msgs/msg/Path",
    "/reference/pose": "geometry_msgs/msg/PoseStamped",
    "/tracking_error": "geometry_msgs/msg/Vector3Stamped",
    "/diagnostics": "diagnostic_msgs/msg/DiagnosticArray",
}


@pytest.fixture(scope="module")
def seen() -> dict[str, list[tuple[float, Any]]]:
    p_obs, p_node = free_port(), free_port()
    observer = Ros2Session(TransportConfig(listen=(endpoint(p_obs),), connect=()), "observer")
    got: dict[str, list[tuple[float, Any]]] = defaultdict(list)
    lock = threading.Lock()

    def keep(topic: str) -> Any:
        def cb(m: Any, t: float) -> None:
            with lock:
                got[topic].append((t, m))

        return cb

    for topic, msgtype in TOPICS.items():
        observer.subscribe(topic, msgtype, keep(topic))
    node_s = Ros2Session(
        TransportConfig(listen=(endpoint(p_node),), connect=(endpoint(p_obs),)), "node"
    )
    robot_s = Ros2Session(TransportConfig(connect=(endpoint(p_node), endpoint(p_obs))), "robot")
    sc = load_scenario("exp6", ["plant.kind=kinematic"])
    node = ControllerNode(
        sc, node_s, NodeOptions(cmd_vel_stamped=False, duration=4.0, path_seconds=2.0)
    )
    # the robot outlives the node, which starts its clock only once odometry arrives
    robot = RobotServer(sc, robot_s, RobotOptions(cmd_vel_stamped=False, duration=6.0))
    out: dict[str, Any] = {}
    threads = [
        threading.Thread(target=lambda: out.setdefault("node", node.run())),
        threading.Thread(target=lambda: out.setdefault("robot", robot.run())),
    ]
    for th in threads:
        th.start()
    for th in threads:
        th.join(timeout=30)
    time.sleep(0.2)
    for s in (robot_s, node_s, observer):
        s.close()
    summary = out["node"]
    assert summary.status == "ok"
    # Real time on a shared machine: a stall may let odometry go stale for a moment, and the
    # watchdog then stops the robot; every stop must be followed by a resume (the watchdog
    # itself is tested in test_closed_loop.py). This test is about what each side publishes.
    kinds = [kind for _, kind in summary.events]
    assert kinds == ["watchdog_stop", "watchdog_resume"] * (len(kinds) // 2)
    assert 150 <= summary.periods <= 202
    assert out["robot"] > 300
    return dict(got)


def test_node_outputs(seen: dict[str, list[tuple[float, Any]]]) -> None:
    cmd = [m for _, m in seen["/cmd_vel"]]
    assert max(abs(m.linear.x) for m in cmd) > 0.3  # plain Twist, and the robot is driven
    assert cmd[-1].linear.x == cmd[-1].angular.z == 0.0  # the stop leaves zero behind
    paths = [m for _, m in seen["/reference/path"]]
    lengths = [len(p.poses) for p in paths]
    assert max(lengths) == lengths[-1] == 2.0 / 0.02  # a rolling 2 s at 50 Hz
    assert lengths == sorted(lengths)  # it grows, one pose a period, up to its span
    assert paths[-1].header.frame_id == "odom"
    assert paths[-1].poses[-1].pose == seen["/reference/pose"][-1][1].pose
    assert all(m.header.frame_id == "base_link" for _, m in seen["/tracking_error"])
    names = {s.name: s for _, m in seen["/diagnostics"] for s in m.status}
    assert set(names) == {"ringnav: inputs", "ringnav: watchdog", "ringnav: limits"}
    # the robot's own odometry and IMU pass every wire check
    assert all(
        s.level == 0 for _, m in seen["/diagnostics"] for s in m.status if "inputs" in s.name
    )
    keys = {kv.key for kv in names["ringnav: watchdog"].values}
    assert {"odometry_age_s", "cmd_vel_timeout_s", "odometry_received"} <= keys
    # exp6 starts 16 cm off its ring: the law asks more than 1 m/s, the limits cut it
    assert any(
        s.name == "ringnav: limits" and s.level == 1
        for _, m in seen["/diagnostics"]
        for s in m.status
    )


def test_robot_outputs(seen: dict[str, list[tuple[float, Any]]]) -> None:
    odom = [m for _, m in seen["/odom"]]
    assert (odom[0].header.frame_id, odom[0].child_frame_id) == ("odom", "base_link")
    cov = np.array([np.asarray(m.pose.covariance).reshape(6, 6) for m in odom])
    assert np.all(np.diff(cov[:, 5, 5]) > 0)
    assert cov[-1, 0, 0] > 0
    assert odom[-1].twist.covariance[0] > 0
    stamps = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in odom])
    assert np.median(np.diff(stamps)) == pytest.approx(0.01, abs=1e-6)  # the encoder rate
    imu = [m for _, m in seen["/imu"]]
    t_imu = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in imu])
    assert np.median(np.diff(t_imu)) == pytest.approx(0.005, abs=1e-6)  # every 200 Hz sample
    assert imu[0].linear_acceleration_covariance[0] == -1.0  # accelerometer off
    assert imu[0].angular_velocity_covariance[8] > 0
    js = [m for _, m in seen["/joint_states"]]
    assert list(js[-1].name) == ["left_wheel_joint", "right_wheel_joint"]
    assert js[-1].position[0] > js[0].position[0]  # encoder angles advance
    (tf,) = seen["/tf"][-1][1].transforms
    assert (tf.header.frame_id, tf.child_frame_id) == ("odom", "base_link")
    assert tf.transform.translation.x == odom[-1].pose.pose.position.x
