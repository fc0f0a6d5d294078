"""Helpers of the ROS 2 tests: free loopback ports, Zenoh sessions that see each other."""

from __future__ import annotations

import socket
import time
from collections.abc import Callable

import pytest

pytest.importorskip("zenoh")
pytest.importorskip("rosbags")


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def endpoint(port: int) -> str:
    return f"tcp/127.0.0.1:{port}"


def wait_for(cond: Callable[[], bool], timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while not cond():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout} s waiting for {what}")
        time.sleep(0.02)
