"""The time-parameterized circular reference: the paper's baseline (Fig. 4, Fig. 7)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ringnav.core.elementary import sincos, wrap
from ringnav.core.errors import require_finite, require_positive
from ringnav.references.base import FloatArray, ReferenceSignals
from ringnav.references.ring import Ring, require_ring

PHASE = 0


def circle_rate(rate: Any, s: Any) -> Any:
    """Phase rate of the circle: ``-rate`` clockwise (``s = +1``), ``+rate`` counter-clockwise."""
    return -s * rate


def circle_signals(
    phi: Any, cx: Any, cy: Any, rho: Any, rate: Any, s: Any
) -> tuple[Any, Any, Any, Any, Any]:
    """``(x_r, y_r, theta_r, v_r, omega_r)`` at phase ``phi``; ``s`` is +1 (cw) or -1 (ccw).

    The point ``(cx + rho cos phi, cy + rho sin phi)``, its tangent heading,
    speed ``rho * rate`` and turn rate ``-s * rate``. Plain arithmetic (floats or
    arrays); THE formula of the circular baseline for every engine.
    """
    c = -s  # +1 for ccw
    sn, cs = sincos(phi)
    return cx + rho * cs, cy + rho * sn, wrap(phi + c * np.pi / 2.0), rho * rate, c * rate


def circle_kernel_signals(
    sa: Any, sb: Any, cx: Any, cy: Any, rho: Any, s: Any, a: Any
) -> tuple[Any, Any, Any, Any, Any]:
    """:func:`circle_signals` in the batch kernels' form (``registry.KernelKind``): the
    phase ``sa``, the rate ``a[0]`` (``reference.mu``)."""
    return circle_signals(sa, cx, cy, rho, a[0], s)


def circle_kernel_rate(
    sa: Any, sb: Any, cx: Any, cy: Any, rho: Any, s: Any, a: Any
) -> tuple[Any, Any]:
    """:func:`circle_rate` in the batch kernels' form: the phase's rate, and 0."""
    return circle_rate(a[0], s), 0.0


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
        require_positive("rate", self.rate)
        require_ring("ring", self.ring)

    @property
    def state_dim(self) -> int:
        """The state is the phase angle."""
        return 1

    def nearest_phase(self, x: float, y: float) -> float:
        """Phase of the ring point nearest ``(x, y)`` (the fair baseline's start)."""
        return self.ring.nearest_phase(x, y)

    def initial_state(self, phase: float) -> FloatArray:
        """The state at a given start phase, rad."""
        require_finite("phase", phase)
        return np.array([float(wrap(phase))], dtype=np.float64)

    def rhs(self, t: float | FloatArray, state: FloatArray) -> FloatArray:
        """Constant phase rate."""
        del t
        return np.full_like(state, circle_rate(self.rate, self.ring.sign))

    def signals(self, t: float | FloatArray, state: FloatArray) -> ReferenceSignals:
        """Position, tangent heading, speed rho*rate and turn rate -/+rate."""
        del t
        phi = state[..., PHASE]
        x_r, y_r, theta_r, v_r, omega_r = circle_signals(
            phi, self.ring.cx, self.ring.cy, self.ring.rho, self.rate, self.ring.sign
        )
        ones = np.ones_like(phi)
        return ReferenceSignals(
            x_r=np.asarray(x_r),
            y_r=np.asarray(y_r),
            theta_r=np.asarray(theta_r),
            v_r=v_r * ones,
            omega_r=omega_r * ones,
        )

    def normalize(self, state: FloatArray) -> FloatArray:
        """Wrap the phase to (-pi, pi] so hours-long runs keep full precision."""
        return wrap(state)
