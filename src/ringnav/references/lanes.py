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

import numpy as np

from ringnav.errors import ConfigError, require_finite, require_positive
from ringnav.references.base import FloatArray, ReferenceSignals
from ringnav.references.ring import Ring
from ringnav.references.vdp import X_R, Y_R, VanDerPol, vdp_field, vdp_turn_rate


def _blend(u: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Quintic smoothstep 10u^3 - 15u^4 + 6u^5 on [0, 1] and its derivative."""
    u = np.clip(u, 0.0, 1.0)
    return u**3 * (10.0 - 15.0 * u + 6.0 * u**2), 30.0 * u**2 * (1.0 - u) ** 2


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
            require_positive("maneuver.lanes", rho)
            lanes.append((t_start, base.ring.with_radius(rho)))
        return cls(base=base, schedule=tuple(lanes), duration=duration)

    def __post_init__(self) -> None:
        require_positive("maneuver.lane_change_time", self.duration)
        last = -np.inf
        for t_start, ring in self.schedule:
            require_finite("maneuver.lanes", t_start)
            if not isinstance(ring, Ring):
                raise ConfigError("maneuver.lanes", f"each lane must be a Ring, got {ring!r}")
            if (ring.cx, ring.cy, ring.direction) != (
                self.base.ring.cx,
                self.base.ring.cy,
                self.base.ring.direction,
            ):
                raise ConfigError(
                    "maneuver.lanes",
                    f"lanes share the centre and direction of {self.base.ring}, got {ring}",
                )
            if t_start < last + self.duration:
                raise ConfigError(
                    "maneuver.lanes",
                    f"lane changes must start at increasing times at least "
                    f"maneuver.lane_change_time = {self.duration} s apart, got {self.schedule}",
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
        """``(rho(t), d rho / dt)``."""
        tt = np.asarray(t, dtype=np.float64)
        rho = np.full_like(tt, self.base.ring.rho)
        rate = np.zeros_like(tt)
        prev = self.base.ring.rho
        for t_start, lane in self.schedule:
            new = lane.rho
            b, db = _blend((tt - t_start) / self.duration)
            rho = rho + (new - prev) * b
            rate = rate + (new - prev) * db / self.duration
            prev = new
        return rho, rate

    def rhs(self, t: float | FloatArray, state: FloatArray) -> FloatArray:
        """(14)-(15) with ``rho = rho(t)``."""
        rho, _ = self.radius(t)
        x = state[..., X_R] - self.base.ring.cx
        y = state[..., Y_R] - self.base.ring.cy
        b = self.base
        return np.stack(vdp_field(x, y, b.mu, b.eps, rho, b.ring.sign), axis=-1)

    def signals(self, t: float | FloatArray, state: FloatArray) -> ReferenceSignals:
        """Heading, speed and turn rate with the lane-change term."""
        b = self.base
        s = b.ring.sign
        rho, rate = self.radius(t)
        x = state[..., X_R] - b.ring.cx
        y = state[..., Y_R] - b.ring.cy
        fx, fy = vdp_field(x, y, b.mu, b.eps, rho, s)
        v2 = fx * fx + fy * fy
        omega = vdp_turn_rate(x, y, b.mu, b.eps, rho, s) + rate * 2.0 * b.eps * rho * y * fx / v2
        return ReferenceSignals(
            x_r=np.asarray(state[..., X_R], dtype=np.float64),
            y_r=np.asarray(state[..., Y_R], dtype=np.float64),
            theta_r=np.asarray(np.arctan2(fy, fx)),
            v_r=np.asarray(np.sqrt(v2)),
            omega_r=np.asarray(omega),
        )

    def normalize(self, state: FloatArray) -> FloatArray:
        """Identity."""
        return state
