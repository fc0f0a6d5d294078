"""``--live``: the Foxglove WebSocket view mirrors what a session sends and receives."""

from __future__ import annotations

import json
import socket
import struct
import time
from typing import Any

import pytest
from zenoh_loopback import endpoint, free_port

from ringnav.errors import ConfigError
from ringnav.ros2.transport import Ros2Session, TransportConfig

pytest.importorskip("foxglove")
ws_client = pytest.importorskip("websockets.sync.client")

from ringnav.ros2.live import LiveView  # noqa: E402


def twist(store: Any, v: float) -> Any:
    T = store.types
    return T["geometry_msgs/msg/TwistStamped"](
        header=T["std_msgs/msg/Header"](
            stamp=T["builtin_interfaces/msg/Time"](sec=1, nanosec=2), frame_id="base_link"
        ),
        twist=T["geometry_msgs/msg/Twist"](
            linear=T["geometry_msgs/msg/Vector3"](x=v, y=0.0, z=0.0),
            angular=T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.5),
        ),
    )


def test_foxglove_sees_the_messages_of_a_session() -> None:
    port = free_port()
    a = Ros2Session(TransportConfig(listen=(endpoint(port),), connect=()), "a")
    b = Ros2Session(TransportConfig(connect=(endpoint(port),)), "b")
    view = LiveView(0)
    b.tap = view.tap
    try:
        received: list[Any] = []
        a.subscribe("/cmd_vel", "geometry_msgs/msg/TwistStamped", lambda m, t: received.append(m))
        pub = b.publisher("/cmd_vel", "geometry_msgs/msg/TwistStamped")
        pub.publish(twist(b.store, 0.0))  # the channel exists once a message went through
        with ws_client.connect(
            f"ws://127.0.0.1:{view.port}", subprotocols=["foxglove.sdk.v1"]
        ) as ws:
            info = json.loads(ws.recv(timeout=5))
            assert info["op"] == "serverInfo"
            adv = json.loads(ws.recv(timeout=5))
            assert adv["op"] == "advertise"
            (ch,) = adv["channels"]
            assert (ch["topic"], ch["encoding"], ch["schemaEncoding"]) == (
                "/cmd_vel",
                "cdr",
                "ros2msg",
            )
            assert ch["schemaName"] == "geometry_msgs/msg/TwistStamped"
            assert ch["schema"].startswith("std_msgs/Header header\ngeometry_msgs/Twist twist\n")
            ws.send(
                json.dumps({"op": "subscribe", "subscriptions": [{"id": 7, "channelId": ch["id"]}]})
            )
            time.sleep(0.3)
            sent = twist(b.store, 0.75)
            pub.publish(sent)
            frame = ws.recv(timeout=5)
        assert isinstance(frame, bytes)
        opcode, sub_id, stamp = struct.unpack_from("<BIQ", frame)
        assert (opcode, sub_id) == (1, 7)  # message data, our subscription
        assert abs(stamp - time.time_ns()) < 10e9
        payload = frame[13:]
        assert payload == bytes(b.store.serialize_cdr(sent, "geometry_msgs/msg/TwistStamped"))
        back = a.store.deserialize_cdr(payload, "geometry_msgs/msg/TwistStamped")
        assert back.twist.linear.x == 0.75
    finally:
        view.close()
        b.close()
        a.close()


def test_a_port_in_use_is_one_line() -> None:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        with pytest.raises(
            ConfigError, match=rf"--live: cannot serve Foxglove on 127\.0\.0\.1:{port}"
        ):
            LiveView(port)
    with pytest.raises(ConfigError, match="TCP port"):
        LiveView(70000)


def test_cli_live_node_without_odometry(capsys: pytest.CaptureFixture[str]) -> None:
    """The whole command: --live serves, no odometry comes, one line and exit 2."""
    from ringnav.cli import main

    argv = ["ros2", "exp6", "--listen", endpoint(free_port()), "--live", "0"]
    assert main([*argv, "--odom-wait", "0.3"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert any(
        line.startswith("ringnav ros2: Foxglove live view on ws://127.0.0.1:") for line in err
    )
    assert err[-1].startswith(
        "ringnav: error: ros2.odom: no nav_msgs/msg/Odometry on /odom within 0.3 s"
    )
