"""The clock the live node and robot run on: the machine's, or a test's.

:class:`SystemClock` is ``time.monotonic``, ``time.sleep`` and ``time.time_ns``.
A test passes a clock whose ``sleep`` advances simulated time and delivers the
messages due meanwhile, so that the node's loop runs unchanged, and fast, on
generated message streams (``tests/ros2/test_wire_property.py``).
"""

from __future__ import annotations

import time
from typing import Protocol


class Clock(Protocol):
    """Monotonic seconds, a sleep, and the wall clock in ns (for stamps)."""

    def monotonic(self) -> float: ...

    def sleep(self, seconds: float) -> None: ...

    def time_ns(self) -> int: ...


class SystemClock:
    """This machine's clocks."""

    def monotonic(self) -> float:
        return time.monotonic()

    def sleep(self, seconds: float) -> None:
        time.sleep(seconds)

    def time_ns(self) -> int:
        return time.time_ns()


SYSTEM_CLOCK: Clock = SystemClock()
