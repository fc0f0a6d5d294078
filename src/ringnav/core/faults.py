"""Faults a real robot has, as a frozen record the simulated robot applies.

Every field is a scenario key under ``faults.`` and every default means "no
fault". Times are seconds from the start of the run (after the gyro
calibration).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from ringnav.core.errors import ConfigError, require_choice, require_nonnegative, require_positive

Wheel = Literal["none", "left", "right"]
WHEELS: tuple[Wheel, ...] = ("none", "left", "right")


@dataclass(frozen=True, slots=True, kw_only=True)
class Faults:
    """Sensor and actuator faults.

    Parameters
    ----------
    encoder_dropout, gyro_dropout : float
        Probability that a sample is lost, in [0, 1).
    latency : float
        Delay between measuring a sample and delivering it to the runtime, s (>= 0).
    gyro_bias_drift : float
        Rate at which the gyro bias changes after calibration, rad/s per s.
    dead_zone : float
        Actuator dead zone: wheel-speed setpoints with ``|w| < dead_zone`` rad/s
        do not move the motor (>= 0).
    slip_friction : float
        Factor on the wheel/floor friction during the slip window (> 0; 1 = none).
    slip_start, slip_duration : float
        The slip window, s.
    stall_wheel : {"none", "left", "right"}
        A wheel that is held at zero speed during the stall window.
    stall_start, stall_duration : float
        The stall window, s.
    blackout_start, blackout_duration : float
        A window during which no sensor sample at all reaches the runtime (a
        serial-link failure); the runtime's watchdog must stop the robot.
    """

    encoder_dropout: float = 0.0
    gyro_dropout: float = 0.0
    latency: float = 0.0
    gyro_bias_drift: float = 0.0
    dead_zone: float = 0.0
    slip_friction: float = 1.0
    slip_start: float = 0.0
    slip_duration: float = 0.0
    stall_wheel: Wheel = "none"
    stall_start: float = 0.0
    stall_duration: float = 0.0
    blackout_start: float = 0.0
    blackout_duration: float = 0.0

    def __post_init__(self) -> None:
        for name in ("encoder_dropout", "gyro_dropout"):
            p = getattr(self, name)
            require_nonnegative(name, p)
            if p >= 1.0:
                raise ConfigError(name, f"must be in [0, 1), got {p!r}")
        for name in (
            "latency",
            "dead_zone",
            "slip_start",
            "slip_duration",
            "stall_start",
            "stall_duration",
            "blackout_start",
            "blackout_duration",
        ):
            require_nonnegative(name, getattr(self, name))
        if not math.isfinite(self.gyro_bias_drift):
            raise ConfigError("gyro_bias_drift", f"must be finite, got {self.gyro_bias_drift}")
        require_positive("slip_friction", self.slip_friction)
        require_choice("stall_wheel", self.stall_wheel, WHEELS)

    @property
    def any(self) -> bool:
        """True when some fault is active."""
        return self != Faults()

    def slipping(self, t: float) -> bool:
        """Inside the slip window at time ``t``."""
        return self.slip_friction != 1.0 and _inside(t, self.slip_start, self.slip_duration)

    def stalled(self, t: float) -> Wheel:
        """The stalled wheel at time ``t`` (``"none"`` outside the window)."""
        if self.stall_wheel != "none" and _inside(t, self.stall_start, self.stall_duration):
            return self.stall_wheel
        return "none"

    def blacked_out(self, t: float) -> bool:
        """Inside the sensor blackout window at time ``t``."""
        return _inside(t, self.blackout_start, self.blackout_duration)


def _inside(t: float, start: float, duration: float) -> bool:
    return duration > 0.0 and start <= t < start + duration


def dead_zone(w: float, width: float) -> float:
    """A motor's dead zone: setpoints below ``width`` in magnitude give zero."""
    return 0.0 if abs(w) < width else w
