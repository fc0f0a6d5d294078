"""The ring every reference, baseline and metric is about: centre, radius, direction."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ringnav.core.errors import ConfigError, require_choice, require_finite, require_positive
from ringnav.references.base import DIRECTIONS, Direction, FloatArray, direction_sign


@dataclass(frozen=True, slots=True, kw_only=True)
class Ring:
    """A circle to reach and circulate on, in a direction.

    Validated once here; every model that needs the ring holds one. Errors name
    the scenario keys (``reference.rho`` and so on) that set it.

    Parameters
    ----------
    cx, cy : float
        Centre, m.
    rho : float
        Radius, m (> 0).
    direction : {"cw", "ccw"}
        Direction of circulation.
    """

    cx: float = 0.0
    cy: float = 0.0
    rho: float
    direction: Direction = "cw"

    def __post_init__(self) -> None:
        require_positive("rho", self.rho)
        require_finite("cx", self.cx)
        require_finite("cy", self.cy)
        require_choice("direction", self.direction, DIRECTIONS)

    @property
    def sign(self) -> float:
        """+1 for clockwise, -1 for counter-clockwise (the convention of (14)-(15))."""
        return direction_sign(self.direction)

    @property
    def clockwise(self) -> bool:
        """True when the ring is circulated clockwise."""
        return self.direction == "cw"

    def with_radius(self, rho: float) -> Ring:
        """The same centre and direction with radius ``rho`` (another lane)."""
        return replace(self, rho=rho)

    def polar_angle(self, x: FloatArray | float, y: FloatArray | float) -> FloatArray:
        """Polar angle of ``(x, y)`` around the centre, rad, in (-pi, pi]."""
        return np.asarray(np.arctan2(y - self.cy, x - self.cx))

    def nearest_phase(self, x: float, y: float) -> float:
        """Polar angle of the ring point nearest ``(x, y)``; 0 at the centre."""
        if np.hypot(x - self.cx, y - self.cy) == 0.0:
            return 0.0
        return float(np.arctan2(y - self.cy, x - self.cx))

    def radius_error(self, x: FloatArray | float, y: FloatArray | float) -> FloatArray:
        """Signed distance from the ring, ``|p - c| - rho``, m (> 0 outside)."""
        return np.asarray(np.hypot(x - self.cx, y - self.cy) - self.rho)


def require_ring(field: str, value: object) -> None:
    """Raise :class:`~ringnav.core.errors.ConfigError` unless ``value`` is a :class:`Ring`."""
    if not isinstance(value, Ring):
        raise ConfigError(
            field, f"must be a Ring(cx=..., cy=..., rho=..., direction=...), got {value!r}"
        )
