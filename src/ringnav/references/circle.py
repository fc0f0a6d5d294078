"""The time-parameterized circular reference: the paper's baseline (Fig. 4, Fig. 7)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ringnav.angles import wrap
from ringnav.errors import require_finite, require_positive
from ringnav.references.base import FloatArray, ReferenceSignals
from ringnav.references.ring import Ring, require_ring

PHASE = 0


@dataclass(frozen=True, slots=True, kw_only=True)
class Circle:
    """A point moving on a circle at constant angular rate.

    ``x_r = cx + rho cos(phi)``, ``y_r = cy + rho sin(phi)``,
    ``dphi/dt = -rate`` (cw) or ``+rate`` (ccw). The state is the phase ``phi``.

    Parameters
    ----------
    rate : float
        Angular rate, rad/s (> 0). The VdP oscillator circulates at ``mu`` on its
        cycle, so ``rate = mu`` is the like-for-like baseline.
    ring : Ring
        The circle: centre, radius and direction of circulation.
    """

    rate: float
    ring: Ring

    def __post_init__(self) -> None:
        require_positive("reference.mu", self.rate)
        require_ring("reference.ring", self.ring)

    @property
    def state_dim(self) -> int:
        """The state is the phase angle."""
        return 1

    def nearest_phase(self, x: float, y: float) -> float:
        """Phase of the ring point nearest ``(x, y)`` (the fair baseline's start)."""
        return self.ring.nearest_phase(x, y)

    def initial_state(self, phase: float) -> FloatArray:
        """The state at a given start phase, rad."""
        require_finite("reference.phase", phase)
        return np.array([float(wrap(phase))], dtype=np.float64)

    def rhs(self, t: float | FloatArray, state: FloatArray) -> FloatArray:
        """Constant phase rate."""
        del t
        return np.full_like(state, -self.ring.sign * self.rate)

    def signals(self, t: float | FloatArray, state: FloatArray) -> ReferenceSignals:
        """Position, tangent heading, speed rho*rate and turn rate -/+rate."""
        del t
        s = -self.ring.sign  # +1 for ccw
        phi = state[..., PHASE]
        ones = np.ones_like(phi)
        return ReferenceSignals(
            x_r=self.ring.cx + self.ring.rho * np.cos(phi),
            y_r=self.ring.cy + self.ring.rho * np.sin(phi),
            theta_r=wrap(phi + s * np.pi / 2.0),
            v_r=self.ring.rho * self.rate * ones,
            omega_r=s * self.rate * ones,
        )

    def normalize(self, state: FloatArray) -> FloatArray:
        """Wrap the phase to (-pi, pi] so hours-long runs keep full precision."""
        return wrap(state)
