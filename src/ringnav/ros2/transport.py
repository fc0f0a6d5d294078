"""ROS 2 over Zenoh without a ROS install: rmw_zenoh's wire contract on ``eclipse-zenoh``.

Needs the optional extra ``ringnav[ros2]`` (``eclipse-zenoh`` for the transport,
``rosbags`` for the message definitions and CDR). :class:`Ros2Session` is one
ROS 2 "context": one Zenoh session with a node's liveliness token, publishers and
subscriptions that follow :mod:`ringnav.ros2.contract`, so that a ROS 2 machine
running ``rmw_zenoh_cpp`` sees the node in ``ros2 node list`` and its topics in
``ros2 topic list``, and exchanges messages with it.

A subscription listens on every type of its topic and checks the type of each
sample from its key expression: a publisher of another type (or of another
definition of the type, a different RIHS01 hash) is reported once, in one line,
and its samples are dropped, never decoded as the wrong type.
"""

from __future__ import annotations

import json
import logging
import re
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

from ringnav.core.errors import ConfigError, require_extra
from ringnav.ros2.contract import (
    DEFAULT_QOS,
    NodeIdentity,
    Qos,
    attachment,
    check_topic,
    gid,
    parse_keyexpr,
    topic_keyexpr,
    topic_wildcard,
    type_hash,
)

LOG = logging.getLogger("ringnav.ros2")

#: Where rmw_zenoh's router listens by default (``ros2 run rmw_zenoh_cpp rmw_zenohd``).
DEFAULT_ROUTER = "tcp/localhost:7447"

_ENDPOINT = re.compile(r"^(tcp|udp|tls|quic|unixsock-stream)/.+$")

Callback = Callable[[Any, float], None]
#: ``tap(topic, msgtype, cdr)``: sees every message sent and received (the live view).
Tap = Callable[[str, str, bytes], None]


class MessagePublisher(Protocol):
    """What the node and the robot publish through."""

    def publish(self, message: Any) -> None: ...


class Session(Protocol):
    """A ROS 2 node's connection: :class:`Ros2Session` (Zenoh) or
    :class:`~ringnav.ros2.rclpy_session.RclpySession` (a ROS 2 install)."""

    store: Any
    store_id: Any
    identity: NodeIdentity
    tap: Tap | None

    @property
    def config(self) -> Any: ...

    def publisher(self, topic: str, msgtype: str, qos: Qos = ...) -> MessagePublisher: ...

    def subscribe(self, topic: str, msgtype: str, callback: Callback, qos: Qos = ...) -> Any: ...

    def close(self) -> None: ...


def _endpoints(field_name: str, values: tuple[str, ...]) -> tuple[str, ...]:
    for v in values:
        if not isinstance(v, str) or not _ENDPOINT.match(v):
            raise ConfigError(
                field_name, f"must be Zenoh endpoints like tcp/127.0.0.1:7447, got {v!r}"
            )
    return tuple(values)


@dataclass(frozen=True, slots=True, kw_only=True)
class TransportConfig:
    """How the Zenoh session is opened.

    Attributes
    ----------
    domain : int
        ROS domain id (``ROS_DOMAIN_ID``), the first chunk of every key, 0-232.
    mode : str
        ``peer`` (rmw_zenoh's mode for nodes) or ``client``.
    connect : tuple of str
        Endpoints to connect to; default rmw_zenoh's router on this machine.
    listen : tuple of str
        Endpoints to listen on (none by default).
    multicast : bool
        Zenoh multicast scouting (off, as in rmw_zenoh: discovery goes through
        the router or the explicit endpoints).
    connect_timeout : float
        Seconds to reach at least one ``connect`` endpoint before giving up (> 0).
    """

    domain: int = 0
    mode: str = "peer"
    connect: tuple[str, ...] = (DEFAULT_ROUTER,)
    listen: tuple[str, ...] = ()
    multicast: bool = False
    connect_timeout: float = 5.0

    def __post_init__(self) -> None:
        if self.mode not in ("peer", "client"):
            raise ConfigError("ros2.mode", f"must be peer or client, got {self.mode!r}")
        _endpoints("ros2.connect", self.connect)
        _endpoints("ros2.listen", self.listen)
        if not self.connect and not self.listen:
            raise ConfigError("ros2.connect", "give at least one --connect or --listen endpoint")
        if not self.connect_timeout > 0:
            raise ConfigError(
                "ros2.connect_timeout", f"must be > 0 s, got {self.connect_timeout!r}"
            )

    def zenoh_config(self) -> Any:
        """The ``zenoh.Config`` of this transport."""
        zenoh = require_extra("zenoh", "ros2", field="ros2", feature="ROS 2 over Zenoh")
        conf = zenoh.Config()
        conf.insert_json5("mode", json.dumps(self.mode))
        conf.insert_json5("connect/endpoints", json.dumps(list(self.connect)))
        conf.insert_json5("listen/endpoints", json.dumps(list(self.listen)))
        conf.insert_json5("scouting/multicast/enabled", json.dumps(self.multicast))
        if self.connect:
            conf.insert_json5("connect/timeout_ms", json.dumps(round(self.connect_timeout * 1e3)))
            conf.insert_json5("connect/exit_on_failure", "true")
        return conf


@dataclass
class Publisher:
    """One ROS 2 publisher: a Zenoh publisher, its liveliness token, its sequence."""

    session: Ros2Session
    topic: str
    msgtype: str
    key: str
    gid: bytes
    handle: Any
    token: Any
    sequence: int = 0

    def publish(self, message: Any) -> None:
        """Serialize ``message`` (a rosbags message of :attr:`msgtype`) and put it."""
        payload = bytes(self.session.store.serialize_cdr(message, self.msgtype))
        self.publish_raw(payload)

    def publish_raw(self, payload: bytes) -> None:
        """Put already serialized CDR bytes, with the rmw_zenoh attachment."""
        self.sequence += 1
        self.handle.put(payload, attachment=attachment(self.sequence, time.time_ns(), self.gid))
        if self.session.tap is not None:
            self.session.tap(self.topic, self.msgtype, payload)


@dataclass
class Subscription:
    """One ROS 2 subscription; ``received`` counts the samples delivered."""

    topic: str
    msgtype: str
    handle: Any = None
    token: Any = None
    received: int = 0
    refused: set[str] = field(default_factory=set)


class Ros2Session:
    """A ROS 2 node on Zenoh: open the session, declare the node, publish, subscribe.

    Raises :class:`~ringnav.core.errors.ConfigError` with one line when the transport
    cannot start (no router or peer reachable, an endpoint in use or malformed).
    """

    def __init__(
        self,
        config: TransportConfig,
        node: str,
        *,
        namespace: str = "/",
        on_problem: Callable[[str], None] | None = None,
    ) -> None:
        zenoh = require_extra("zenoh", "ros2", field="ros2", feature="ROS 2 over Zenoh")
        typesys = require_extra("rosbags.typesys", "ros2", field="ros2", feature="ROS 2 messages")
        self.config = config
        #: message definitions: ROS 2 Jazzy's (the types used are the same in Kilted)
        self.store_id = typesys.Stores.ROS2_JAZZY
        self.store = typesys.get_typestore(self.store_id)
        self._problem = on_problem or (lambda line: LOG.warning("%s", line))
        where = ", ".join(config.connect or config.listen)
        try:
            self.z = zenoh.open(config.zenoh_config())
        except Exception as exc:  # zenoh raises ZError; one line, no traceback
            detail = str(exc).split(" at /")[0].split("\n")[0]
            hint = (
                " (start a router: ros2 run rmw_zenoh_cpp rmw_zenohd, or give --connect/--listen)"
                if DEFAULT_ROUTER in config.connect
                else ""
            )
            raise ConfigError(
                "ros2.transport", f"cannot start the Zenoh transport on {where}: {detail}{hint}"
            ) from None
        self.identity = NodeIdentity(
            domain=config.domain, node=node, namespace=namespace, zid=str(self.z.zid())
        )
        self._tokens = [self.z.liveliness().declare_token(self.identity.node_token())]
        self._next_id = 1
        self._lock = threading.Lock()
        self.publishers: list[Publisher] = []
        self.subscriptions: list[Subscription] = []
        self.tap: Tap | None = None

    def _entity_id(self) -> int:
        with self._lock:
            self._next_id += 1
            return self._next_id

    def publisher(self, topic: str, msgtype: str, qos: Qos = DEFAULT_QOS) -> Publisher:
        """Declare a publisher of ``msgtype`` on ``topic`` (and its liveliness token)."""
        zenoh = require_extra("zenoh", "ros2")
        topic = check_topic("topic", topic)
        key = topic_keyexpr(self.config.domain, topic, msgtype)
        token_key = self.identity.endpoint_token(self._entity_id(), "MP", topic, msgtype, qos)
        reliability = (
            zenoh.Reliability.RELIABLE
            if qos.reliability == "reliable"
            else zenoh.Reliability.BEST_EFFORT
        )
        # express: no batching, each message leaves at once (the command's latency)
        handle = self.z.declare_publisher(
            key,
            congestion_control=zenoh.CongestionControl.DROP,
            reliability=reliability,
            express=True,
        )
        pub = Publisher(
            session=self,
            topic=topic,
            msgtype=msgtype,
            key=key,
            gid=gid(token_key),
            handle=handle,
            token=self.z.liveliness().declare_token(token_key),
        )
        self.publishers.append(pub)
        return pub

    def subscribe(
        self,
        topic: str,
        msgtype: str,
        callback: Callback,
        qos: Qos = DEFAULT_QOS,
        *,
        hint: str = "",
    ) -> Subscription:
        """Call ``callback(message, monotonic receive time)`` for each sample of ``msgtype``.

        Samples of another type on ``topic`` are dropped and reported once per type
        (``hint`` ends that line: what to do about it).
        """
        topic = check_topic("topic", topic)
        expected = type_hash(msgtype)
        sub = Subscription(topic=topic, msgtype=msgtype)
        token_key = self.identity.endpoint_token(self._entity_id(), "MS", topic, msgtype, qos)

        def handler(sample: Any) -> None:
            t_recv = time.monotonic()
            parsed = parse_keyexpr(str(sample.key_expr))
            if parsed is None:
                return
            _, _, got_type, got_hash = parsed
            if got_type != msgtype or got_hash != expected:
                what = f"{got_type} ({got_hash[:15]}...)"
                if what not in sub.refused:
                    sub.refused.add(what)
                    self._problem(
                        f"topic {topic}: a publisher sends {what}, expected {msgtype} "
                        f"({expected[:15]}...); its messages are ignored{hint}"
                    )
                return
            payload = sample.payload.to_bytes()
            try:
                message = self.store.deserialize_cdr(payload, msgtype)
            except Exception as exc:  # a malformed payload is reported, not raised in zenoh
                if "payload" not in sub.refused:
                    sub.refused.add("payload")
                    self._problem(f"topic {topic}: a {msgtype} that does not decode ({exc})")
                return
            sub.received += 1
            if self.tap is not None:
                self.tap(topic, msgtype, payload)
            callback(message, t_recv)

        sub.handle = self.z.declare_subscriber(topic_wildcard(self.config.domain, topic), handler)
        sub.token = self.z.liveliness().declare_token(token_key)
        self.subscriptions.append(sub)
        return sub

    def close(self) -> None:
        """Undeclare everything and close the session (idempotent)."""
        if self.z.is_closed():
            return
        self.z.close()

    def __enter__(self) -> Ros2Session:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
