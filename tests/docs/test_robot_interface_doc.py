"""The worked hardware example of docs/ROBOT-INTERFACE.md runs against a fake serial port."""

from __future__ import annotations

import math
import re
import sys
import types
from pathlib import Path

import pytest

from ringnav.plants.robot import Robot

DOC = Path(__file__).resolve().parents[2] / "docs" / "ROBOT-INTERFACE.md"


def _blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", DOC.read_text(), flags=re.S)


class FakeSerial:
    """Stands in for ``serial.Serial``: records writes, serves queued bytes."""

    def __init__(self, port: str, baud: int, timeout: float) -> None:
        self.port, self.baud = port, baud
        self.written: list[bytes] = []
        self.incoming = b""

    @property
    def in_waiting(self) -> int:
        return len(self.incoming)

    def read(self, n: int) -> bytes:
        out, self.incoming = self.incoming[:n], self.incoming[n:]
        return out

    def write(self, data: bytes) -> int:
        self.written.append(data)
        return len(data)


@pytest.fixture
def serial_robot_class(monkeypatch: pytest.MonkeyPatch) -> type:
    fake = types.ModuleType("serial")
    fake.Serial = FakeSerial  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "serial", fake)
    namespace: dict[str, object] = {}
    exec(compile(_blocks()[0], str(DOC), "exec"), namespace)
    cls = namespace["SerialRobot"]
    assert isinstance(cls, type)
    return cls


def test_serial_robot_implements_the_protocol_and_parses_lines(serial_robot_class: type) -> None:
    robot = serial_robot_class("/dev/fake")
    assert isinstance(robot, Robot)
    robot.send(1.5, -2.0)
    assert robot._link.written == [b"W 1.5000 -2.0000\n"]
    robot._link.incoming = b"E 1000000 10 12\nG 1005000 131\nE 1010000 20 2"
    batch = robot.read()
    assert [(s.left, s.right) for s in batch.encoders] == [(10, 12)]
    assert batch.imu[0].gyro_z == pytest.approx(math.pi / 180)
    assert batch.imu[0].t - batch.encoders[0].t == pytest.approx(0.005)
    robot._link.incoming = b"4\n"
    assert [(s.left, s.right) for s in robot.read().encoders] == [(20, 24)]


def test_the_run_snippet_compiles() -> None:
    blocks = _blocks()
    assert len(blocks) == 2
    compile(blocks[1], str(DOC), "exec")
    assert "run_runtime(" in blocks[1]
