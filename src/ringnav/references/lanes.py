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

from dataclasses import dataclass

import numpy as np

from ringnav.errors import ConfigError, require_finite, require_positive
from ringnav.references.base import FloatArray, ReferenceSignals
from ringnav.references.base import direction_sign as _sign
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
        The oscillator (mu, eps, centre, direction) and the initial lane ``base.rho``.
    schedule : tuple of (float, float)
        ``(t_start, rho_new)`` pairs, s and m, with increasing start times at
        least ``duration`` apart: at ``t_start`` the radius starts moving to
        ``rho_new``.
    duration : float
        Duration of each lane change, s (> 0).
    """

    base: VanDerPol
    schedule: tuple[tuple[float, float], ...]
    duration: float

    def __post_init__(self) -> None:
        require_positive("maneuver.lane_change_time", self.duration)
        last = -np.inf
        for t_start, rho in self.schedule:
            require_finite("maneuver.lanes", t_start)
            require_positive("maneuver.lanes", rho)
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

    def radius(self, t: float | FloatArray) -> tuple[FloatArray, FloatArray]:
        """``(rho(t), d rho / dt)``."""
        tt = np.asarray(t, dtype=np.float64)
        rho = np.full_like(tt, self.base.rho)
        rate = np.zeros_like(tt)
        prev = self.base.rho
        for t_start, new in self.schedule:
            b, db = _blend((tt - t_start) / self.duration)
            rho = rho + (new - prev) * b
            rate = rate + (new - prev) * db / self.duration
            prev = new
        return rho, rate

    def rhs(self, t: float | FloatArray, state: FloatArray) -> FloatArray:
        """(14)-(15) with ``rho = rho(t)``."""
        rho, _ = self.radius(t)
        x = state[..., X_R] - self.base.cx
        y = state[..., Y_R] - self.base.cy
        b = self.base
        return np.stack(vdp_field(x, y, b.mu, b.eps, rho, _sign(b.direction)), axis=-1)

    def signals(self, t: float | FloatArray, state: FloatArray) -> ReferenceSignals:
        """Heading, speed and turn rate with the lane-change term."""
        b = self.base
        s = _sign(b.direction)
        rho, rate = self.radius(t)
        x = state[..., X_R] - b.cx
        y = state[..., Y_R] - b.cy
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
