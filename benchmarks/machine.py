"""What the benchmark scripts record about the machine they ran on (imported by them)."""

from __future__ import annotations

import os
import platform
import time
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

T = TypeVar("T")


def cpu_model() -> str:
    """The CPU's model name: Linux's /proc/cpuinfo, else ``platform.processor()``."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def pin_to_one_core() -> None:
    """Run this process on one CPU core (where the OS allows it), for CPU-time rates."""
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})


def best_cpu(fn: Callable[[], T], repeat: int) -> tuple[T, float, float]:
    """``(what fn returned, CPU s, wall s)`` of the call, of ``repeat``, with the least CPU time."""
    best: tuple[T, float, float] | None = None
    for _ in range(repeat):
        c0, w0 = time.process_time(), time.perf_counter()
        out = fn()
        c, w = time.process_time() - c0, time.perf_counter() - w0
        if best is None or c < best[1]:
            best = (out, c, w)
    if best is None:
        raise ValueError(f"repeat must be >= 1, got {repeat}")
    return best
