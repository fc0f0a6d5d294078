"""``--live``: the Foxglove WebSocket view mirrors what a session sends and receives."""

from __future__ import annotations

import json
import socket
import struct
import time
from typing import Any

import pytest
from zenoh_loopback import endpoint, free_port

from ringnav.core.errors import ConfigError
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


def server_info(port: int, origin: str | None) -> dict[str, Any]:
    """The first message of a handshake sending ``Origin: origin`` (None: no header)."""
    with ws_client.connect(
        f"ws://127.0.0.1:{port}", subprotocols=["foxglove.sdk.v1"], origin=origin, open_timeout=5
    ) as ws:
        return dict(json.loads(ws.recv(timeout=5)))


def refused_status(port: int, origin: str) -> int:
    """The HTTP status of a handshake that the gate refuses."""
    from websockets.exceptions import InvalidStatus

    with pytest.raises(InvalidStatus) as refused:
        server_info(port, origin)
    return int(refused.value.response.status_code)


@pytest.fixture
def view() -> Any:
    lines: list[str] = []
    v = LiveView(0, on_refused=lines.append)
    v.lines = lines
    yield v
    v.close()


def test_a_page_of_another_origin_is_refused(view: Any) -> None:
    for origin in (
        "http://evil.example",
        "https://evil.example:8765",
        "http://localhost.evil.example",
        "http://127.0.0.1.evil.example",
        "null",  # a sandboxed frame of any site
        "file://evil.example",
        "ws://localhost",
    ):
        assert refused_status(view.port, origin) == 403, origin
    refused_status(view.port, "http://evil.example")  # again: not reported twice
    assert view.lines[0] == (
        "live view refused a WebSocket handshake from origin 'http://evil.example' "
        "(--live-origin ORIGIN serves a web origin)"
    )
    assert len(view.lines) == 7


def test_local_pages_and_programs_are_served(view: Any) -> None:
    for origin in (
        None,  # a program (the Foxglove desktop app, a script): browsers always send one
        "http://localhost:5173",
        "http://127.0.0.1",
        "https://LOCALHOST:8443",
        "http://[::1]:8080",
        "file://",  # a page of a file here: an Electron app (Foxglove desktop) may send it
    ):
        assert server_info(view.port, origin)["op"] == "serverInfo", origin
    assert view.lines == []


def test_two_origin_headers_are_refused(view: Any) -> None:
    with socket.create_connection(("127.0.0.1", view.port), timeout=5) as s:
        s.sendall(
            b"GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
            b"Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n"
            b"Sec-WebSocket-Protocol: foxglove.sdk.v1\r\n"
            b"Origin: http://localhost\r\norigin: http://evil.example\r\n\r\n"
        )
        assert s.recv(64).startswith(b"HTTP/1.1 403 Forbidden\r\n")


def test_a_named_origin_is_served() -> None:
    v = LiveView(0, origins=("https://app.foxglove.dev:443", "http://10.0.0.5:3000"))
    try:
        assert server_info(v.port, "https://app.foxglove.dev")["op"] == "serverInfo"
        assert server_info(v.port, "http://10.0.0.5:3000")["op"] == "serverInfo"
        assert refused_status(v.port, "http://app.foxglove.dev") == 403  # another scheme
        assert refused_status(v.port, "http://10.0.0.5:3001") == 403  # another port
        assert refused_status(v.port, "http://evil.example") == 403
    finally:
        v.close()


def test_the_foxglove_server_behind_the_gate_refuses_browsers(view: Any) -> None:
    """A page that finds the backend's port cannot use it: TLS with a certificate no one trusts."""
    import ssl

    backend = f"127.0.0.1:{view.backend_port}"
    with pytest.raises(ssl.SSLCertVerificationError):  # wss:// as a browser checks it
        ws_client.connect(f"wss://{backend}", subprotocols=["foxglove.sdk.v1"]).close()
    with pytest.raises(Exception, match="did not receive a valid HTTP response"):  # ws://
        ws_client.connect(f"ws://{backend}", subprotocols=["foxglove.sdk.v1"]).close()


def test_cli_live_origin_is_checked(capsys: pytest.CaptureFixture[str]) -> None:
    from ringnav.cli import main

    argv = ["ros2", "exp6", "--listen", endpoint(free_port()), "--odom-wait", "0.3"]
    for bad in ("https://app.foxglove.dev/path", "*", "null", "ftp://host"):
        assert main([*argv, "--live", "0", "--live-origin", bad]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert err[-1] == (
            "ringnav: error: --live-origin: must be a web origin, scheme://host[:port] with "
            f"scheme http or https (no path), got {bad!r}"
        )
    assert main([*argv, "--live-origin", "https://app.foxglove.dev"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1] == (
        "ringnav: error: --live-origin: names who may see the live view: give --live too"
    )
