"""ROS 2 over Zenoh in one process: messages, liveliness tokens, wrong types, bad starts."""

from __future__ import annotations

import sys
import threading
import time
from typing import Any

import pytest
from zenoh_loopback import endpoint, free_port, wait_for

from ringnav.cli import main
from ringnav.core.errors import ConfigError
from ringnav.ros2.contract import TYPE_HASHES, parse_attachment
from ringnav.ros2.node import ControllerNode, NodeOptions
from ringnav.ros2.transport import Ros2Session, TransportConfig
from ringnav.scenarios.loader import load_scenario


@pytest.fixture
def pair() -> Any:
    """Two ROS 2 sessions on loopback: ``a`` listens, ``b`` connects (no multicast)."""
    port = free_port()
    a = Ros2Session(TransportConfig(listen=(endpoint(port),), connect=()), "node_a")
    b = Ros2Session(TransportConfig(connect=(endpoint(port),)), "node_b")
    yield a, b
    b.close()
    a.close()


def test_publish_subscribe_and_graph(pair: Any) -> None:
    a, b = pair
    zenoh = pytest.importorskip("zenoh")
    got: list[Any] = []
    raw: list[Any] = []
    a.subscribe("/cmd_vel", "geometry_msgs/msg/TwistStamped", lambda m, t: got.append(m))
    a.z.declare_subscriber("0/cmd_vel/**", lambda s: raw.append(s.attachment.to_bytes()))
    # what `ros2 topic list` reads: the liveliness tokens, with their history
    tokens: list[str] = []
    a.z.liveliness().declare_subscriber(
        "@ros2_lv/0/**", lambda s: tokens.append(str(s.key_expr)), history=True
    )
    pub = b.publisher("/cmd_vel", "geometry_msgs/msg/TwistStamped")
    wait_for(lambda: any("/MP/" in k for k in tokens), 5.0, "the publisher's token")
    time.sleep(0.2)
    m = b.store.types

    def twist(i: int) -> Any:
        return m["geometry_msgs/msg/TwistStamped"](
            header=m["std_msgs/msg/Header"](
                stamp=m["builtin_interfaces/msg/Time"](sec=1, nanosec=i), frame_id="base_link"
            ),
            twist=m["geometry_msgs/msg/Twist"](
                linear=m["geometry_msgs/msg/Vector3"](x=0.1 * i, y=0.0, z=0.0),
                angular=m["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=-0.2),
            ),
        )

    # a stream, as a node publishes: the first puts may leave before the route is up
    i = 0
    deadline = time.monotonic() + 10.0
    while len(got) < 3 and time.monotonic() < deadline:
        pub.publish(twist(i))
        i += 1
        time.sleep(0.05)
    assert len(got) >= 3
    first = got[0].header.stamp.nanosec
    assert [g.header.stamp.nanosec for g in got[:3]] == [first, first + 1, first + 2]
    assert got[1].twist.linear.x == pytest.approx(0.1 * (first + 1))
    assert got[0].header.frame_id == "base_link"
    seqs = [s[0] for s in map(parse_attachment, raw) if s]
    assert seqs[:3] == [first + 1, first + 2, first + 3]  # rmw_zenoh counts from 1
    assert all(len(s[2]) == 16 for s in map(parse_attachment, raw) if s)
    zid_b = str(b.z.zid())
    assert f"@ros2_lv/0/{zid_b}/0/0/NN/%/%/node_b" in tokens
    stamped = TYPE_HASHES["geometry_msgs/msg/TwistStamped"]
    mp = [k for k in tokens if "/MP/" in k]
    assert mp == [
        f"@ros2_lv/0/{zid_b}/0/2/MP/%/%/node_b/%cmd_vel/"
        f"geometry_msgs::msg::dds_::TwistStamped_/{stamped}/::,10:,:,:,,"
    ]
    assert any("/MS/" in k and "node_a/%cmd_vel" in k for k in tokens)
    assert zenoh is not None


def test_a_wrong_type_is_refused_in_one_line(pair: Any) -> None:
    a, b = pair
    problems: list[str] = []
    a._problem = problems.append
    got: list[Any] = []
    a.subscribe("/odom", "nav_msgs/msg/Odometry", lambda m, t: got.append(m))
    time.sleep(0.3)
    pub = b.publisher("/odom", "geometry_msgs/msg/Twist")
    m = b.store.types
    v = m["geometry_msgs/msg/Vector3"](x=1.0, y=0.0, z=0.0)
    deadline = time.monotonic() + 10.0
    while not problems and time.monotonic() < deadline:
        pub.publish(m["geometry_msgs/msg/Twist"](linear=v, angular=v))
        time.sleep(0.05)
    for _ in range(5):  # more of the same: no second line
        pub.publish(m["geometry_msgs/msg/Twist"](linear=v, angular=v))
    time.sleep(0.3)
    assert got == []
    assert len(problems) == 1
    assert problems[0].startswith(
        "topic /odom: a publisher sends geometry_msgs/msg/Twist (RIHS01_9c45bf16...), "
        "expected nav_msgs/msg/Odometry"
    )


def test_odometry_that_never_arrives(pair: Any) -> None:
    """The node commands exactly zero while it waits, then gives up with one line."""
    a, b = pair
    cmds: list[Any] = []
    a.subscribe("/cmd_vel", "geometry_msgs/msg/TwistStamped", lambda m, t: cmds.append(m))
    time.sleep(0.2)
    sc = load_scenario("exp6", ["plant.kind=kinematic"])
    node = ControllerNode(sc, b, NodeOptions(odom_wait=0.5))
    with pytest.raises(ConfigError, match=r"no nav_msgs/msg/Odometry on /odom within 0.5 s"):
        node.run(threading.Event())
    wait_for(lambda: len(cmds) >= 10, 2.0, "the zero commands")
    assert all(c.twist.linear.x == 0.0 and c.twist.angular.z == 0.0 for c in cmds)


def test_a_transport_that_cannot_start() -> None:
    dead = endpoint(free_port())
    with pytest.raises(ConfigError, match=r"cannot start the Zenoh transport on tcp/127\.0\.0\.1"):
        Ros2Session(TransportConfig(connect=(dead,), connect_timeout=0.5), "n")
    port = free_port()
    first = Ros2Session(TransportConfig(listen=(endpoint(port),), connect=()), "n")
    try:
        with pytest.raises(ConfigError, match="Address already in use"):
            Ros2Session(TransportConfig(listen=(endpoint(port),), connect=()), "n")
    finally:
        first.close()
    with pytest.raises(ConfigError, match=r"ros2\.connect: must be Zenoh endpoints"):
        TransportConfig(connect=("localhost:7447",))


def test_cli_bad_transport_is_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    port = free_port()
    first = Ros2Session(TransportConfig(listen=(endpoint(port),), connect=()), "n")
    try:
        code = main(["ros2", "exp6", "--listen", endpoint(port), "--quiet"])
    finally:
        first.close()
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1
    assert err[0].startswith("ringnav: error: ros2.transport: cannot start the Zenoh transport")
    assert main(["ros2", "exp6", "--connect", "7447"]) == 2
    assert "--connect" in capsys.readouterr().err


def test_the_robot_says_how_to_take_a_plain_twist(pair: Any) -> None:
    from ringnav.ros2.robot import RobotOptions, RobotServer

    a, b = pair
    problems: list[str] = []
    a._problem = problems.append
    RobotServer(load_scenario("exp6", ["plant.kind=kinematic"]), a, RobotOptions())
    pub = b.publisher("/cmd_vel", "geometry_msgs/msg/Twist")
    m = b.store.types
    v = m["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)
    deadline = time.monotonic() + 10.0
    while not problems and time.monotonic() < deadline:
        pub.publish(m["geometry_msgs/msg/Twist"](linear=v, angular=v))
        time.sleep(0.05)
    (line,) = problems
    assert line.startswith("topic /cmd_vel: a publisher sends geometry_msgs/msg/Twist")
    assert line.endswith(
        "ignored (for geometry_msgs/msg/Twist run ringnav ros2-robot with --twist)"
    )


def test_a_republished_old_odometry_is_not_fresh() -> None:
    from ringnav.io.messages import Messages
    from ringnav.io.options import BagOptions
    from ringnav.ros2.node import _Latest

    msgs = Messages(BagOptions())
    latest = _Latest(0.5)
    latest.odom(msgs.odometry(5_000_000_000, "base_link", 1.0, 2.0, 0.0, 0.0, 0.0, 0.0), 10.0)
    latest.odom(msgs.odometry(5_000_000_000, "base_link", 1.0, 2.0, 0.0, 0.0, 0.0, 0.0), 11.0)
    pose, age, count = latest.get(11.0)
    assert (pose, age, count) == ((1.0, 2.0, 0.0), 1.0, 2)  # same stamp: 1 s old
    latest.odom(msgs.odometry(7_000_000_000, "base_link", 1.5, 2.0, 0.0, 0.0, 0.0, 0.0), 12.0)
    assert latest.get(12.0) == ((1.5, 2.0, 0.0), 0.0, 3)
    # a message that fails its checks is dropped and counted, never the pose
    latest.odom(msgs.odometry(8_000_000_000, "map", 0.0, 0.0, 0.0, 0.0, 0.0, 0.0), 13.0)
    assert latest.get(13.0) == ((1.5, 2.0, 0.0), 1.0, 3)
    assert latest.counts.values() == {"dropped /odom frame": "1"}


def test_missing_extra_names_it(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setitem(sys.modules, "zenoh", None)
    monkeypatch.setattr("importlib.util.find_spec", lambda name, *a: None)  # no rclpy either
    assert main(["ros2", "exp6", "--listen", endpoint(free_port())]) == 3
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        "ringnav: error: ros2: ROS 2 over Zenoh needs the optional extra: "
        "pip install 'ringnav[ros2]'"
    ]
