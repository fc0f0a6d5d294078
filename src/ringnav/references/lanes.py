"""Lane changes on a multi-lane ring: the oscillator with a time-varying radius.

The paper's future work proposes "extensions to multi-lane scenarios through
adaptive modulation of the oscillator parameters". Changing ``rho`` is enough:
the modified Van der Pol flow then spirals from one lane onto the other by
itself, with no planner. A step in ``rho`` would make the tangent heading (16)
jump, so the radius moves between lanes along a smooth quintic blend of
duration ``duration``: ``rho(t)`` is C2, and so is the reference heading.

With ``rho`` varying the turn rate gains one term. From
``theta_r = atan2(f_y, f_x)`` and ``d f_y / d rho = 2 eps rho y`` (``f_x`` does not
depend on ``rho``),

    omega_r = (21)  +  rho_dot * 2 eps rho y f_x / v_r^2 .
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ringnav.core.elementary import maximum, minimum
from ringnav.core.errors import ConfigError, require_finite, require_positive
from ringnav.references.base import FloatArray, ReferenceSignals
from ringnav.references.ring import Ring
from ringnav.references.vdp import (
    X_R,
    Y_R,
    VanDerPol,
    vdp_field,
    vdp_heading_speed,
    vdp_turn_rate,
)


def lane_blend(u: Any) -> tuple[Any, Any]:
    """Quintic smoothstep ``10u^3 - 15u^4 + 6u^5`` of ``u`` clipped to [0, 1] and its
    derivative."""
    u = minimum(maximum(u, 0.0), 1.0)
    return u**3 * (10.0 - 15.0 * u + 6.0 * u**2), 30.0 * u**2 * (1.0 - u) ** 2


def lane_radius(t: Any, rho0: Any, duration: Any, starts: Any, radii: Any) -> tuple[Any, Any]:
    """``(rho(t), d rho / dt)`` of the lane schedule; THE formula of the lane changes.

    ``rho0`` is the first lane's radius; ``starts[i]`` and ``radii[i]`` (tuples of
    equal length) the start time of the ``i``-th change and the radius it moves to,
    each over ``duration`` s. Floats or arrays (element-wise); a change to the radius
    the previous one reached adds exactly zero, so a schedule may be padded with its
    last lane (the batch kernels' fixed number of lanes).
    """
    rho = rho0
    rate = 0.0 * rho0
    prev = rho0
    for i in range(len(radii)):
        new = radii[i]
        b, db = lane_blend((t - starts[i]) / duration)
        rho = rho + (new - prev) * b
        rate = rate + (new - prev) * db / duration
        prev = new
    return rho, rate


def lane_turn_rate(x: Any, y: Any, mu: Any, eps: Any, rho: Any, rate: Any, s: Any) -> Any:
    """Turn rate with the radius moving at ``rate``: (21) plus ``rate 2 eps rho y f_x / v_r^2``.

    ``(x, y)`` relative to the centre, ``rho`` the radius at this time.
    """
    fx, fy = vdp_field(x, y, mu, eps, rho, s)
    lane = rate * 2.0 * eps * rho * y * fx / (fx * fx + fy * fy)
    return vdp_turn_rate(x, y, mu, eps, rho, s) + lane


def lane_signals(
    x: Any, y: Any, cx: Any, cy: Any, mu: Any, eps: Any, rho: Any, rate: Any, s: Any
) -> tuple[Any, Any, Any, Any, Any]:
    """``(x_r, y_r, theta_r, v_r, omega_r)`` at the state ``(x, y)`` when the radius is
    ``rho`` and moves at ``rate``: heading (16), speed (19), :func:`lane_turn_rate`."""
    rx = x - cx
    ry = y - cy
    theta_r, v_r = vdp_heading_speed(rx, ry, mu, eps, rho, s)
    return x, y, theta_r, v_r, lane_turn_rate(rx, ry, mu, eps, rho, rate, s)


@dataclass(frozen=True, slots=True, kw_only=True)
class LaneChangingVanDerPol:
    """The modified VdP reference whose ring radius follows a lane schedule.

    Parameters
    ----------
    base : VanDerPol
        The oscillator (mu, eps) and the initial lane ``base.ring``.
    schedule : tuple of (float, Ring)
        ``(t_start, ring)`` pairs, s and rings of the same centre and direction
        as ``base.ring``, with increasing start times at least ``duration``
        apart: at ``t_start`` the radius starts moving to ``ring.rho``.
        :meth:`from_radii` builds it from ``(t_start, rho)`` pairs, as the
        scenario key ``maneuver.lanes`` gives them.
    duration : float
        Duration of each lane change, s (> 0).
    """

    base: VanDerPol
    schedule: tuple[tuple[float, Ring], ...]
    duration: float

    @classmethod
    def from_radii(
        cls, *, base: VanDerPol, schedule: Sequence[tuple[float, float]], duration: float
    ) -> LaneChangingVanDerPol:
        """Lanes given as ``(t_start, rho_new)`` pairs (``maneuver.lanes``) around ``base.ring``."""
        lanes = []
        for t_start, rho in schedule:
            require_positive("schedule", rho)
            lanes.append((t_start, base.ring.with_radius(rho)))
        return cls(base=base, schedule=tuple(lanes), duration=duration)

    def __post_init__(self) -> None:
        require_positive("duration", self.duration)
        last = -np.inf
        for t_start, ring in self.schedule:
            require_finite("schedule", t_start)
            if not isinstance(ring, Ring):
                raise ConfigError("schedule", f"each lane must be a Ring, got {ring!r}")
            if (ring.cx, ring.cy, ring.direction) != (
                self.base.ring.cx,
                self.base.ring.cy,
                self.base.ring.direction,
            ):
                raise ConfigError(
                    "schedule",
                    f"lanes share the centre and direction of {self.base.ring}, got {ring}",
                )
            if t_start < last + self.duration:
                raise ConfigError(
                    "schedule",
                    f"lane changes must start at increasing times at least the lane-change "
                    f"duration ({self.duration} s) apart, got {self.schedule}",
                )
            last = t_start

    @property
    def state_dim(self) -> int:
        """The state is the planar position, as for :class:`VanDerPol`."""
        return 2

    @property
    def ring(self) -> Ring:
        """The ring the reference ends on: the last lane."""
        return self.schedule[-1][1] if self.schedule else self.base.ring

    def radius(self, t: float | FloatArray) -> tuple[FloatArray, FloatArray]:
        """``(rho(t), d rho / dt)`` (:func:`lane_radius`)."""
        tt = np.asarray(t, dtype=np.float64)
        starts = tuple(t_start for t_start, _ in self.schedule)
        radii = tuple(lane.rho for _, lane in self.schedule)
        rho, rate = lane_radius(tt, self.base.ring.rho, self.duration, starts, radii)
        return np.broadcast_to(rho, tt.shape).copy(), np.broadcast_to(rate, tt.shape).copy()

    def rhs(self, t: float | FloatArray, state: FloatArray) -> FloatArray:
        """(14)-(15) with ``rho = rho(t)``."""
        rho, _ = self.radius(t)
        x = state[..., X_R] - self.base.ring.cx
        y = state[..., Y_R] - self.base.ring.cy
        b = self.base
        return np.stack(vdp_field(x, y, b.mu, b.eps, rho, b.ring.sign), axis=-1)

    def signals(self, t: float | FloatArray, state: FloatArray) -> ReferenceSignals:
        """Heading, speed and turn rate with the lane-change term (:func:`lane_signals`)."""
        b = self.base
        rho, rate = self.radius(t)
        return ReferenceSignals.of(
            lane_signals(
                state[..., X_R], state[..., Y_R], b.ring.cx, b.ring.cy, b.mu, b.eps, rho, rate,
                b.ring.sign,
            )
        )  # fmt: skip

    def normalize(self, state: FloatArray) -> FloatArray:
        """Identity."""
        return state
