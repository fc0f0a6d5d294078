"""The modified Van der Pol oscillator used as a ring reference, eqs. (14)-(16), (19), (21).

The oscillator of the paper is

    dx_r/dt = mu * y_r                                              (14)
    dy_r/dt = -mu * x_r - eps * (x_r^2 + y_r^2 - rho^2) * y_r        (15)

with positions taken relative to the ring centre. Its limit cycle is the circle
of radius ``rho`` (Theorem 1); the centre is its only (unstable) equilibrium.

Direction of circulation. (14)-(15) circulate clockwise: on the cycle the polar
angle changes at ``-mu`` (NOTES item 3). The paper's proposed reversal,
``f -> -f``, is the time-reversed flow and makes the cycle repelling (NOTES
item 4). Counter-clockwise here is the mirror image ``y -> -y`` of (14)-(15),

    dx_r/dt = -mu * y_r
    dy_r/dt =  mu * x_r - eps * (r^2 - rho^2) * y_r,

which keeps the cycle attracting. With ``s = +1`` (cw) or ``-1`` (ccw) both are

    dx_r/dt = s * mu * y_r,   dy_r/dt = -s * mu * x_r - eps * (r^2 - rho^2) * y_r.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ringnav.core.elementary import atan2, hypot
from ringnav.core.errors import ConfigError, require_finite, require_positive
from ringnav.references.base import FloatArray, ReferenceSignals
from ringnav.references.ring import Ring, require_ring

X_R, Y_R = 0, 1


def vdp_field(x: Any, y: Any, mu: Any, eps: Any, rho: Any, s: Any) -> tuple[Any, Any]:
    """Vector field (14)-(15) at ``(x, y)`` relative to the centre; ``s`` is +1 (cw) or -1 (ccw).

    Plain arithmetic: floats, or arrays element-wise. THE formula of (14)-(15):
    the single-run engine and every batch kernel call it.
    """
    delta = x * x + y * y - rho * rho
    smu = s * mu  # -(s mu) x equals (-s) mu x exactly
    return smu * y, -smu * x - eps * delta * y


def vdp_turn_rate(x: Any, y: Any, mu: Any, eps: Any, rho: Any, s: Any) -> Any:
    """Closed-form turn rate (21) at ``(x, y)`` relative to the centre (mirrored for ``s = -1``).

    Its denominator equals ``v_r**2`` and vanishes only at the centre.
    """
    y2 = y * y
    r2 = x * x + y2
    delta = r2 - rho * rho
    # Products, not powers: a float's ** raises on overflow, and numpy's y**4 calls pow
    # where a compiled kernel multiplies, so the two would round differently.
    num = mu * (
        2.0 * (eps * eps) * delta * (y2 * y2) - s * mu * eps * x * y * delta - (mu * mu) * r2
    )
    den = (mu * mu) * r2 + 2.0 * s * mu * eps * x * y * delta + (eps * eps) * (delta * delta) * y2
    return s * num / den


def vdp_heading_speed(x: Any, y: Any, mu: Any, eps: Any, rho: Any, s: Any) -> tuple[Any, Any]:
    """Tangent heading (16) ``atan2(dy_r/dt, dx_r/dt)`` (NOTES item 1) and speed (19) ``|f|``."""
    fx, fy = vdp_field(x, y, mu, eps, rho, s)
    return atan2(fy, fx), hypot(fx, fy)


def vdp_signals(
    x: Any, y: Any, cx: Any, cy: Any, mu: Any, eps: Any, rho: Any, s: Any
) -> tuple[Any, Any, Any, Any, Any]:
    """``(x_r, y_r, theta_r, v_r, omega_r)`` at the oscillator state ``(x, y)``.

    Heading (16), speed (19) and turn rate (21), for a ring centred at ``(cx, cy)``.
    """
    rx = x - cx
    ry = y - cy
    theta_r, v_r = vdp_heading_speed(rx, ry, mu, eps, rho, s)
    return x, y, theta_r, v_r, vdp_turn_rate(rx, ry, mu, eps, rho, s)


@dataclass(frozen=True, slots=True, kw_only=True)
class VanDerPol:
    """Modified Van der Pol reference generator (14)-(16), (19), (21).

    Parameters
    ----------
    mu : float
        Angular rate on the cycle, rad/s (> 0). The period on the cycle is 2*pi/mu.
    eps : float
        Strength of the radial attraction, 1/(m^2 s) (> 0).
    ring : Ring
        The limit cycle: centre, radius ``rho`` and direction of circulation
        (both directions keep the cycle attracting).
    """

    mu: float
    eps: float
    ring: Ring

    def __post_init__(self) -> None:
        require_positive("mu", self.mu)
        require_positive("eps", self.eps)
        require_ring("ring", self.ring)

    @property
    def state_dim(self) -> int:
        """The reference state is the planar position ``(x_r, y_r)``."""
        return 2

    def initial_state(self, x0: float, y0: float) -> FloatArray:
        """The state at ``(x0, y0)``; the centre (the unstable equilibrium) is refused."""
        require_finite("x0", x0)
        require_finite("y0", y0)
        if np.hypot(x0 - self.ring.cx, y0 - self.ring.cy) <= 1e-9 * self.ring.rho:
            raise ConfigError(
                "x0",
                f"the reference starts at the ring centre ({self.ring.cx}, {self.ring.cy}), the "
                "oscillator's unstable equilibrium, and would never move; start it "
                "anywhere else",
            )
        return np.array([x0, y0], dtype=np.float64)

    def rhs(self, t: float | FloatArray, state: FloatArray) -> FloatArray:
        """Vector field (14)-(15) (mirrored for ``ccw``). ``t`` is unused (autonomous)."""
        del t
        return np.stack(self._field(state), axis=-1)

    def _field(self, state: FloatArray) -> tuple[FloatArray, FloatArray]:
        x = state[..., X_R] - self.ring.cx
        y = state[..., Y_R] - self.ring.cy
        return vdp_field(x, y, self.mu, self.eps, self.ring.rho, self.ring.sign)

    def _heading_speed(self, state: FloatArray) -> tuple[FloatArray, FloatArray]:
        x = state[..., X_R] - self.ring.cx
        y = state[..., Y_R] - self.ring.cy
        return vdp_heading_speed(x, y, self.mu, self.eps, self.ring.rho, self.ring.sign)

    def speed(self, state: FloatArray) -> FloatArray:
        """Reference speed v_r = |f|, eq. (19), m/s."""
        return np.asarray(self._heading_speed(state)[1])

    def turn_rate(self, state: FloatArray) -> FloatArray:
        """Closed-form reference turn rate omega_r, eq. (21), rad/s.

        For ``ccw`` this is (21) of the mirrored oscillator: the sign flips and so
        do the ``x_r * y_r`` terms. Its denominator equals ``v_r**2`` and vanishes
        only at the centre.
        """
        x = state[..., X_R] - self.ring.cx
        y = state[..., Y_R] - self.ring.cy
        return np.asarray(vdp_turn_rate(x, y, self.mu, self.eps, self.ring.rho, self.ring.sign))

    def heading(self, state: FloatArray) -> FloatArray:
        """Tangent heading atan2(dy_r/dt, dx_r/dt), eq. (16) read as in NOTES item 1."""
        return np.asarray(self._heading_speed(state)[0])

    def signals(self, t: float | FloatArray, state: FloatArray) -> ReferenceSignals:
        """Reference configuration and velocities at ``state``."""
        del t
        r = self.ring
        x_r, y_r, theta_r, v_r, omega_r = vdp_signals(
            state[..., X_R], state[..., Y_R], r.cx, r.cy, self.mu, self.eps, r.rho, r.sign
        )
        return ReferenceSignals(
            x_r=np.asarray(x_r, dtype=np.float64),
            y_r=np.asarray(y_r, dtype=np.float64),
            theta_r=np.asarray(theta_r),
            v_r=np.asarray(v_r),
            omega_r=np.asarray(omega_r),
        )

    def normalize(self, state: FloatArray) -> FloatArray:
        """Identity: positions need no canonical form."""
        return state
