"""A ROS 2 session and a clock in one process, in simulated time, for the wire tests.

:class:`FakeWire` is both the :class:`~ringnav.ros2.clock.Clock` and the
:class:`~ringnav.ros2.transport.Session` of a node or a robot: ``sleep`` moves
simulated time on and delivers the messages that fall due meanwhile, in order,
to the subscriptions of their topic, with their delivery time as receive time.
Published messages are kept with the simulated time they left at. Nothing goes
over a network, nothing waits for real time: a 3 s node run takes a fraction of
a second, so hypothesis can drive the unchanged loop with many streams.
"""

from __future__ import annotations

import heapq
import itertools
from collections import defaultdict
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import pytest

pytest.importorskip("rosbags")

from rosbags.typesys import Stores, get_typestore

from ringnav.ros2.contract import NodeIdentity

#: The wall clock of simulated time 0, ns (stamps are this plus the simulated time).
WALL0 = 1_700_000_000 * 1_000_000_000


@dataclass
class _Publisher:
    wire: FakeWire
    topic: str

    def publish(self, message: Any) -> None:
        self.wire.sent[self.topic].append((self.wire.t, message))


@dataclass
class FakeWire:
    """Simulated time, subscriptions and a queue of messages to deliver."""

    t: float = 0.0
    sent: dict[str, list[tuple[float, Any]]] = field(default_factory=lambda: defaultdict(list))
    subs: dict[str, list[Callable[[Any, float], None]]] = field(
        default_factory=lambda: defaultdict(list)
    )
    queue: list[tuple[float, int, str, Any]] = field(default_factory=list)
    seq: itertools.count[int] = field(default_factory=itertools.count)

    def __post_init__(self) -> None:
        self.store_id = Stores.ROS2_JAZZY
        self.store = get_typestore(self.store_id)
        self.identity = NodeIdentity(domain=0, node="fake", zid="0")
        self.tap = None

    # -- the clock ----------------------------------------------------------------------
    def monotonic(self) -> float:
        return self.t

    def time_ns(self) -> int:
        return WALL0 + round(self.t * 1e9)

    def sleep(self, seconds: float) -> None:
        end = self.t + max(0.0, seconds)
        while self.queue and self.queue[0][0] <= end:
            t, _, topic, msg = heapq.heappop(self.queue)
            self.t = max(self.t, t)
            for cb in self.subs[topic]:
                cb(msg, self.t)
        self.t = end

    # -- the session --------------------------------------------------------------------
    @property
    def config(self) -> Any:
        return None

    def publisher(self, topic: str, msgtype: str, qos: Any = None) -> _Publisher:
        return _Publisher(self, topic)

    def subscribe(
        self, topic: str, msgtype: str, callback: Callable[[Any, float], None], qos: Any = None
    ) -> None:
        self.subs[topic].append(callback)

    def close(self) -> None:
        pass

    # -- the test's side ----------------------------------------------------------------
    def deliver(self, t: float, topic: str, msg: Any) -> None:
        """Deliver ``msg`` on ``topic`` at simulated time ``t``."""
        heapq.heappush(self.queue, (t, next(self.seq), topic, msg))

    def stamp(self, t: float) -> Any:
        """A ``builtin_interfaces/Time`` of simulated time ``t`` on the wall clock."""
        ns = WALL0 + round(t * 1e9)
        return self.store.types["builtin_interfaces/msg/Time"](
            sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000
        )
