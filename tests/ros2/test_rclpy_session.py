"""The rclpy transport's glue, on a stand-in for rclpy (no ROS 2 install here).

The stand-in records what ringnav asks of rclpy (contexts, domain, QoS profiles,
message types, raw CDR publish and ``raw=True`` subscriptions) and loops published
bytes back to the subscriptions of the same topic, like an RMW on one machine.
"""

from __future__ import annotations

import enum
import sys
import threading
import types
from collections import defaultdict
from typing import Any

import pytest

from ringnav.cli import build_parser
from ringnav.cli.ros2 import _transport
from ringnav.core.errors import ConfigError
from ringnav.ros2.node import ControllerNode, NodeOptions
from ringnav.ros2.robot import RobotOptions, RobotServer
from ringnav.scenarios.loader import load_scenario

pytest.importorskip("rosbags")


class _Policy(enum.Enum):
    KEEP_LAST = 1
    RELIABLE = 2
    BEST_EFFORT = 3
    VOLATILE = 4
    TRANSIENT_LOCAL = 5


class _QoSProfile:
    def __init__(self, **kw: Any) -> None:
        self.kw = kw


class _Executor:
    def __init__(self, context: Any) -> None:
        self.done = threading.Event()

    def add_node(self, node: Any) -> None:
        pass

    def spin(self) -> None:
        self.done.wait()

    def shutdown(self) -> None:
        self.done.set()


class _Pub:
    def __init__(self, bus: FakeRclpy, topic: str) -> None:
        self.bus, self.topic = bus, topic

    def publish(self, data: Any) -> None:
        assert isinstance(data, bytes)  # serialized CDR, published raw
        for cb in list(self.bus.subs[self.topic]):
            cb(data)


class _Node:
    def __init__(self, bus: FakeRclpy, name: str) -> None:
        self.bus, self.name = bus, name

    def create_publisher(self, cls: Any, topic: str, qos: Any) -> _Pub:
        self.bus.types[topic].add(cls.msgtype)
        self.bus.profiles[f"{self.name} pub {topic}"] = qos.kw
        return _Pub(self.bus, topic)

    def create_subscription(
        self, cls: Any, topic: str, cb: Any, qos: Any, raw: bool = False
    ) -> object:
        assert raw
        self.bus.types[topic].add(cls.msgtype)
        self.bus.profiles[f"{self.name} sub {topic}"] = qos.kw
        self.bus.subs[topic].append(cb)
        return object()

    def destroy_node(self) -> None:
        pass


class FakeRclpy:
    """rclpy, rclpy.executors, rclpy.qos and rosidl_runtime_py.utilities, in memory."""

    def __init__(self) -> None:
        self.subs: dict[str, list[Any]] = defaultdict(list)
        self.types: dict[str, set[str]] = defaultdict(set)
        self.profiles: dict[str, Any] = {}
        self.domains: list[int] = []
        self.nodes: list[str] = []
        self.shut = 0
        self.modules = {
            "rclpy": types.SimpleNamespace(
                Context=object, init=self._init, create_node=self._create_node,
                shutdown=self._shutdown,
            ),
            "rclpy.executors": types.SimpleNamespace(SingleThreadedExecutor=_Executor),
            "rclpy.qos": types.SimpleNamespace(
                QoSProfile=_QoSProfile,
                HistoryPolicy=_Policy,
                ReliabilityPolicy=_Policy,
                DurabilityPolicy=_Policy,
            ),
            "rosidl_runtime_py": types.SimpleNamespace(),
            "rosidl_runtime_py.utilities": types.SimpleNamespace(
                get_message=lambda msgtype: types.SimpleNamespace(msgtype=msgtype)
            ),
        }  # fmt: skip

    def _init(self, context: Any, domain_id: int) -> None:
        self.domains.append(domain_id)

    def _create_node(self, name: str, namespace: str, context: Any) -> _Node:
        self.nodes.append(f"{namespace.rstrip('/')}/{name}")
        return _Node(self, name)

    def _shutdown(self, context: Any) -> None:
        self.shut += 1


@pytest.fixture
def fake(monkeypatch: pytest.MonkeyPatch) -> FakeRclpy:
    f = FakeRclpy()
    for name, module in f.modules.items():
        monkeypatch.setitem(sys.modules, name, module)
    monkeypatch.setattr("importlib.util.find_spec", lambda name, *a: name == "rclpy" or None)
    return f


def test_auto_picks_rclpy_when_importable(fake: FakeRclpy) -> None:
    parse = build_parser().parse_args
    assert _transport(parse(["ros2", "exp6"])) == "rclpy"
    assert _transport(parse(["ros2", "exp6", "--connect", "tcp/127.0.0.1:7447"])) == "zenoh"
    assert _transport(parse(["ros2", "exp6", "--transport", "zenoh"])) == "zenoh"
    with pytest.raises(ConfigError, match="--transport"):
        _transport(parse(["ros2", "exp6", "--transport", "rclpy", "--listen", "tcp/[::]:1"]))


def test_node_drives_robot_over_rclpy(fake: FakeRclpy) -> None:
    from ringnav.ros2.rclpy_session import RclpySession

    sc = load_scenario("exp6", ["plant.kind=kinematic"])
    seen: list[float] = []
    with (
        RclpySession("ringnav_controller", domain=3) as node_s,
        RclpySession("ringnav_robot", domain=3, namespace="/sim") as robot_s,
    ):
        node_s.subscribe(
            "/cmd_vel", "geometry_msgs/msg/TwistStamped", lambda m, t: seen.append(m.twist.linear.x)
        )
        node = ControllerNode(sc, node_s, NodeOptions(duration=2.0))
        robot = RobotServer(sc, robot_s, RobotOptions(duration=2.5))
        out: dict[str, Any] = {}
        th = threading.Thread(target=lambda: out.setdefault("robot", robot.run()))
        th.start()
        summary = node.run()
        th.join(timeout=30)
    assert fake.domains == [3, 3]
    assert fake.nodes == ["/ringnav_controller", "/sim/ringnav_robot"]
    assert fake.shut == 2
    assert summary.status == "ok"
    assert summary.odometry > 100  # /odom came through rclpy
    assert max(seen) > 0.3  # and the commands went back
    assert fake.types["/cmd_vel"] == {"geometry_msgs/msg/TwistStamped"}
    assert fake.types["/odom"] == {"nav_msgs/msg/Odometry"}
    imu = fake.profiles["ringnav_robot pub /imu"]
    assert imu["reliability"].name == "BEST_EFFORT"
    assert imu["depth"] == 5
    assert fake.profiles["ringnav_controller pub /cmd_vel"]["reliability"].name == "RELIABLE"
