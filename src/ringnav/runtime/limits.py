"""Velocity and acceleration limits, and the (v, omega) -> wheel speed map.

The limits carry the names of ros2_control's ``diff_drive_controller``
parameters (``linear.x.max_velocity``, ``linear.x.max_acceleration``,
``angular.z.max_velocity``, ``angular.z.max_acceleration``) and act the same
way as its speed limiter: the commanded velocity is clamped to
``[-max_velocity, max_velocity]``, then its change from the previous command is
clamped to ``max_acceleration * dt``. Each axis is limited on its own.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ringnav.core.errors import require_positive
from ringnav.plants.robot import DriveGeometry


@dataclass(frozen=True, slots=True, kw_only=True)
class AxisLimits:
    """Limits of one axis: ``max_velocity`` (m/s or rad/s) and ``max_acceleration``
    (m/s^2 or rad/s^2); both > 0, ``math.inf`` for none."""

    max_velocity: float = math.inf
    max_acceleration: float = math.inf
    name: str = "axis"

    def __post_init__(self) -> None:
        for attr in ("max_velocity", "max_acceleration"):
            value = getattr(self, attr)
            if value != math.inf:
                require_positive(f"{self.name}.{attr}", value)

    def clamp(self, target: float) -> float:
        """``target`` clamped to ``[-max_velocity, max_velocity]``."""
        return min(max(target, -self.max_velocity), self.max_velocity)

    def limit(self, target: float, previous: float, dt: float) -> float:
        """The limited command given the previous one and the period ``dt`` s."""
        v = self.clamp(target)
        step = self.max_acceleration * dt
        return min(max(v, previous - step), previous + step)


@dataclass(frozen=True, slots=True, kw_only=True)
class DiffDriveLimits:
    """``linear.x`` and ``angular.z`` limits of diff_drive_controller."""

    linear_x: AxisLimits = field(default_factory=lambda: AxisLimits(name="linear.x"))
    angular_z: AxisLimits = field(default_factory=lambda: AxisLimits(name="angular.z"))

    def limit(
        self, v: float, omega: float, previous: tuple[float, float], dt: float
    ) -> tuple[float, float]:
        """Limited ``(v, omega)``."""
        return (
            self.linear_x.limit(v, previous[0], dt),
            self.angular_z.limit(omega, previous[1], dt),
        )


def wheel_speeds(v: float, omega: float, g: DriveGeometry) -> tuple[float, float]:
    """Wheel angular speeds ``((v - omega b/2)/r, (v + omega b/2)/r)``, rad/s (left, right)."""
    half = 0.5 * g.wheel_separation * omega
    return (v - half) / g.wheel_radius, (v + half) / g.wheel_radius


def body_velocity(left: float, right: float, g: DriveGeometry) -> tuple[float, float]:
    """The inverse map: ``(v, omega)`` from wheel speeds, rad/s."""
    r = g.wheel_radius
    return 0.5 * r * (left + right), r * (right - left) / g.wheel_separation
