"""``--live``: a Foxglove WebSocket server mirroring a ROS 2 session's messages.

Needs the optional extra ``ringnav[live]`` (``foxglove-sdk``). Every message the
node or the robot publishes, and every one it receives, is logged to a Foxglove
channel of the same topic, with the ``ros2msg`` schema of its type (ROS 2 Jazzy's
definition, as ``rosbags`` generates it) and the CDR payload as it went on the
wire, so Foxglove (*Open connection*, ``ws://localhost:8765``) shows the live loop
without a bag and without ROS.

Only local pages and programs are served: :mod:`ringnav.ros2.origin_gate` refuses a
handshake from a web page of another origin unless ``--live-origin`` names it.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any

from ringnav.core.errors import ConfigError, require_extra
from ringnav.ros2.origin_gate import OriginGate, OriginRule, self_signed

#: Foxglove's default WebSocket port.
DEFAULT_PORT = 8765


class LiveView:
    """A Foxglove WebSocket server behind an origin gate; :meth:`tap` logs one message to it.

    Parameters
    ----------
    port : int
        The port served on ``host`` (0: one the system chooses).
    host : str
        The address served (default 127.0.0.1).
    origins : tuple of str
        Web origins served besides the local ones (``--live-origin``; see
        :class:`~ringnav.ros2.origin_gate.OriginRule`).
    on_refused : callable, optional
        Told once, in a line, of each origin whose handshake was refused.
    """

    def __init__(
        self,
        port: int = DEFAULT_PORT,
        *,
        host: str = "127.0.0.1",
        origins: tuple[str, ...] = (),
        on_refused: Callable[[str], None] | None = None,
    ) -> None:
        self._fox = require_extra("foxglove", "live", field="--live", feature="the live view")
        typesys = require_extra("rosbags.typesys", "live", field="--live")
        if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
            raise ConfigError("--live", f"must be a TCP port in [0, 65535], got {port!r}")
        rule = OriginRule(allowed=origins)
        self._store = typesys.get_typestore(typesys.Stores.ROS2_JAZZY)
        cert, key = self_signed()
        self.server = self._fox.start_server(
            name="ringnav", host="127.0.0.1", port=0, tls_cert=cert, tls_key=key
        )

        def refused(origin: str) -> None:
            if on_refused is not None:  # repr: the header's text reaches no terminal raw
                on_refused(
                    f"live view refused a WebSocket handshake from origin {origin[:200]!r} "
                    "(--live-origin ORIGIN serves a web origin)"
                )

        try:
            self.gate = OriginGate(
                rule,
                host=host,
                port=port,
                backend_port=int(self.server.port),
                backend_cert=cert,
                on_refused=refused,
            )
        except OSError as exc:  # one line, not a traceback
            self.server.stop()
            raise ConfigError(
                "--live", f"cannot serve Foxglove on {host}:{port}: {exc.strerror or exc}"
            ) from None
        self._channels: dict[str, Any] = {}
        self._lock = threading.Lock()

    @property
    def port(self) -> int:
        """The port served (the one chosen by the system for port 0)."""
        return self.gate.port

    @property
    def backend_port(self) -> int:
        """The Foxglove server's own loopback port (TLS; only the gate trusts its certificate)."""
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
        """Stop the gate and the server."""
        self.gate.close()
        self.server.stop()
