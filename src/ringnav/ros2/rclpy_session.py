"""The node and the robot on ``rclpy``, when a ROS 2 install provides it.

:class:`RclpySession` offers the surface of :class:`~ringnav.ros2.transport.Ros2Session`
(``publisher``, ``subscribe``, ``identity``, ``store``, ``close``) on an rclpy node,
so the ROS 2 machine's own RMW (Fast DDS, Cyclone DDS, rmw_zenoh) carries the
messages and its discovery applies. Messages still come from ``rosbags`` and cross
rclpy as serialized CDR (``Publisher.publish(bytes)``, ``raw=True`` subscriptions),
so no generated Python message class is touched beyond its type support.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass
from typing import Any

from ringnav.core.errors import require_extra
from ringnav.ros2.contract import DEFAULT_QOS, NodeIdentity, Qos, check_topic, type_hash
from ringnav.ros2.transport import Callback, Tap


@dataclass(frozen=True, slots=True)
class RclpyConfig:
    """What the commands read of a session's configuration."""

    domain: int


class _Publisher:
    def __init__(self, session: RclpySession, handle: Any, topic: str, msgtype: str) -> None:
        self.session, self.handle, self.topic, self.msgtype = session, handle, topic, msgtype

    def publish(self, message: Any) -> None:
        payload = bytes(self.session.store.serialize_cdr(message, self.msgtype))
        self.handle.publish(payload)
        if self.session.tap is not None:
            self.session.tap(self.topic, self.msgtype, payload)


class RclpySession:
    """A ROS 2 node on rclpy with its own context and a spinning executor thread."""

    def __init__(self, node: str, *, domain: int = 0, namespace: str = "/") -> None:
        rclpy = require_extra("rclpy", "ros2", field="ros2.transport", feature="rclpy")
        executors = require_extra("rclpy.executors", "ros2", field="ros2.transport")
        self._qos_mod = require_extra("rclpy.qos", "ros2", field="ros2.transport")
        utilities = require_extra("rosidl_runtime_py.utilities", "ros2", field="ros2.transport")
        typesys = require_extra("rosbags.typesys", "ros2", field="ros2", feature="ROS 2 messages")
        self._get_message = utilities.get_message
        self.store_id = typesys.Stores.ROS2_JAZZY
        self.store = typesys.get_typestore(self.store_id)
        self.config = RclpyConfig(domain=domain)
        self.identity = NodeIdentity(domain=domain, node=node, namespace=namespace, zid="rclpy")
        self._rclpy = rclpy
        self._context = rclpy.Context()
        rclpy.init(context=self._context, domain_id=domain)
        self._node = rclpy.create_node(node, namespace=namespace, context=self._context)
        self._executor = executors.SingleThreadedExecutor(context=self._context)
        self._executor.add_node(self._node)
        self._spin = threading.Thread(target=self._executor.spin, daemon=True)
        self._spin.start()
        self._closed = False
        self.tap: Tap | None = None

    def _profile(self, qos: Qos) -> Any:
        q = self._qos_mod
        return q.QoSProfile(
            depth=qos.depth,
            history=q.HistoryPolicy.KEEP_LAST,
            reliability=(
                q.ReliabilityPolicy.RELIABLE
                if qos.reliability == "reliable"
                else q.ReliabilityPolicy.BEST_EFFORT
            ),
            durability=(
                q.DurabilityPolicy.VOLATILE
                if qos.durability == "volatile"
                else q.DurabilityPolicy.TRANSIENT_LOCAL
            ),
        )

    def publisher(self, topic: str, msgtype: str, qos: Qos = DEFAULT_QOS) -> _Publisher:
        """An rclpy publisher of ``msgtype`` on ``topic``."""
        type_hash(msgtype)  # one of the types ringnav speaks
        topic = check_topic("topic", topic)
        handle = self._node.create_publisher(self._get_message(msgtype), topic, self._profile(qos))
        return _Publisher(self, handle, topic, msgtype)

    def subscribe(
        self, topic: str, msgtype: str, callback: Callback, qos: Qos = DEFAULT_QOS
    ) -> Any:
        """``callback(message, monotonic receive time)`` for each message (raw CDR in)."""
        type_hash(msgtype)
        topic = check_topic("topic", topic)

        def on_raw(raw: bytes) -> None:
            t_recv = time.monotonic()
            if self.tap is not None:
                self.tap(topic, msgtype, bytes(raw))
            callback(self.store.deserialize_cdr(bytes(raw), msgtype), t_recv)

        return self._node.create_subscription(
            self._get_message(msgtype),
            topic,
            on_raw,
            self._profile(qos),
            raw=True,
        )

    def close(self) -> None:
        """Stop spinning, destroy the node, shut the context down (idempotent)."""
        if self._closed:
            return
        self._closed = True
        self._executor.shutdown()
        self._node.destroy_node()
        self._rclpy.shutdown(context=self._context)

    def __enter__(self) -> RclpySession:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
