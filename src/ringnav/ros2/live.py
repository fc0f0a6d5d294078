"""``--live``: a Foxglove WebSocket server mirroring a ROS 2 session's messages.

Needs the optional extra ``ringnav[live]`` (``foxglove-sdk``). Every message the
node or the robot publishes, and every one it receives, is logged to a Foxglove
channel of the same topic, with the ``ros2msg`` schema of its type (ROS 2 Jazzy's
definition, as ``rosbags`` generates it) and the CDR payload as it went on the
wire, so Foxglove (*Open connection*, ``ws://localhost:8765``) shows the live loop
without a bag and without ROS.
"""

from __future__ import annotations

import threading
import time
from typing import Any

from ringnav.errors import ConfigError, require_extra

#: Foxglove's default WebSocket port.
DEFAULT_PORT = 8765


class LiveView:
    """A Foxglove WebSocket server; :meth:`tap` logs one message to it."""

    def __init__(self, port: int = DEFAULT_PORT, *, host: str = "127.0.0.1") -> None:
        self._fox = require_extra("foxglove", "live", field="--live", feature="the live view")
        typesys = require_extra("rosbags.typesys", "live", field="--live")
        if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
            raise ConfigError("--live", f"must be a TCP port in [0, 65535], got {port!r}")
        self._store = typesys.get_typestore(typesys.Stores.ROS2_JAZZY)
        try:
            self.server = self._fox.start_server(name="ringnav", host=host, port=port)
        except Exception as exc:  # one line, not the SDK's traceback
            raise ConfigError(
                "--live", f"cannot serve Foxglove on {host}:{port}: {str(exc).splitlines()[0]}"
            ) from None
        self._channels: dict[str, Any] = {}
        self._lock = threading.Lock()

    @property
    def port(self) -> int:
        """The port the server listens on (the one chosen by the system for port 0)."""
        return int(self.server.port)

    def _channel(self, topic: str, msgtype: str) -> Any:
        with self._lock:
            ch = self._channels.get(topic)
            if ch is None:
                text, _ = self._store.generate_msgdef(msgtype, ros_version=2)
                schema = self._fox.Schema(name=msgtype, encoding="ros2msg", data=text.encode())
                ch = self._fox.Channel(topic, schema=schema, message_encoding="cdr")
                self._channels[topic] = ch
            return ch

    def tap(self, topic: str, msgtype: str, payload: bytes) -> None:
        """Log one CDR message of ``msgtype`` on ``topic``, stamped now."""
        self._channel(topic, msgtype).log(payload, log_time=time.time_ns())

    def close(self) -> None:
        """Stop the server."""
        self.server.stop()
