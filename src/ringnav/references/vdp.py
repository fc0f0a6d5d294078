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

import numpy as np

from ringnav.errors import ConfigError, require_finite, require_positive
from ringnav.references.base import FloatArray, ReferenceSignals
from ringnav.references.ring import Ring, require_ring

X_R, Y_R = 0, 1


def vdp_field(
    x: FloatArray, y: FloatArray, mu: float, eps: float, rho: float | FloatArray, s: float
) -> tuple[FloatArray, FloatArray]:
    """Vector field (14)-(15) at ``(x, y)`` relative to the centre; ``s`` is +1 (cw) or -1 (ccw)."""
    delta = x * x + y * y - rho**2
    return s * mu * y, -s * mu * x - eps * delta * y


def vdp_turn_rate(
    x: FloatArray, y: FloatArray, mu: float, eps: float, rho: float | FloatArray, s: float
) -> FloatArray:
    """Closed-form turn rate (21) at ``(x, y)`` relative to the centre (mirrored for ``s = -1``)."""
    r2 = x * x + y * y
    delta = r2 - rho**2
    num = mu * (2.0 * eps**2 * delta * y**4 - s * mu * eps * x * y * delta - mu**2 * r2)
    den = mu**2 * r2 + 2.0 * s * mu * eps * x * y * delta + eps**2 * delta**2 * y**2
    return np.asarray(s * num / den)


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
        require_positive("reference.mu", self.mu)
        require_positive("reference.eps", self.eps)
        require_ring("reference.ring", self.ring)

    @property
    def state_dim(self) -> int:
        """The reference state is the planar position ``(x_r, y_r)``."""
        return 2

    def initial_state(self, x0: float, y0: float) -> FloatArray:
        """The state at ``(x0, y0)``; the centre (the unstable equilibrium) is refused."""
        require_finite("reference.x0", x0)
        require_finite("reference.y0", y0)
        if np.hypot(x0 - self.ring.cx, y0 - self.ring.cy) <= 1e-9 * self.ring.rho:
            raise ConfigError(
                "reference.x0",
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

    def speed(self, state: FloatArray) -> FloatArray:
        """Reference speed v_r = |f|, eq. (19), m/s."""
        fx, fy = self._field(state)
        return np.asarray(np.hypot(fx, fy))

    def turn_rate(self, state: FloatArray) -> FloatArray:
        """Closed-form reference turn rate omega_r, eq. (21), rad/s.

        For ``ccw`` this is (21) of the mirrored oscillator: the sign flips and so
        do the ``x_r * y_r`` terms. Its denominator equals ``v_r**2`` and vanishes
        only at the centre.
        """
        x = state[..., X_R] - self.ring.cx
        y = state[..., Y_R] - self.ring.cy
        return vdp_turn_rate(x, y, self.mu, self.eps, self.ring.rho, self.ring.sign)

    def heading(self, state: FloatArray) -> FloatArray:
        """Tangent heading atan2(dy_r/dt, dx_r/dt), eq. (16) read as in NOTES item 1."""
        fx, fy = self._field(state)
        return np.asarray(np.arctan2(fy, fx))

    def signals(self, t: float | FloatArray, state: FloatArray) -> ReferenceSignals:
        """Reference configuration and velocities at ``state``."""
        del t
        fx, fy = self._field(state)
        return ReferenceSignals(
            x_r=np.asarray(state[..., X_R], dtype=np.float64),
            y_r=np.asarray(state[..., Y_R], dtype=np.float64),
            theta_r=np.asarray(np.arctan2(fy, fx)),
            v_r=np.asarray(np.hypot(fx, fy)),
            omega_r=self.turn_rate(state),
        )

    def normalize(self, state: FloatArray) -> FloatArray:
        """Identity: positions need no canonical form."""
        return state
