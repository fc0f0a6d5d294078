"""A speed governor for the Van der Pol reference: same path, bounded speed and turn rate.

Off the cycle the reference speed (19) grows roughly like ``eps * r^3`` (NOTES
item 6), so a reference started far from the ring asks for speeds no wheel can
give. The governor re-times the oscillator without changing its orbits. With the
oscillator's own time ``tau`` and the field ``f`` of (14)-(15),

    dx_r/dt = lambda(x_r, y_r) * f(x_r, y_r),
    lambda  = min(1, v_max / v_r, omega_max / |omega_r|),

where ``v_r`` (19) and ``omega_r`` (21) are the ungoverned values at the same
state. Because ``lambda > 0`` is a scalar function of the state, the governed
flow has the same trajectories (as sets) and the same direction of motion: the
geometric path, the invariant cycle and its attractivity are those of Theorem 1.
Only the speed along the path changes:

* the tangent heading (16) is a function of the state only, so ``theta_r`` is
  unchanged;
* the speed is ``|lambda f| = lambda v_r``;
* ``d theta_r / dt = grad(theta_r) . (lambda f) = lambda omega_r`` exactly, even
  though ``lambda`` varies along the motion (``omega_r`` is the tangent's rate of
  turn per unit oscillator time).

So (18) holds with ``(lambda v_r, lambda omega_r)``, which is all the tracking
laws (26)-(27) need. ``lambda`` is continuous and Lipschitz (a minimum of
smooth positive functions away from the centre), so solutions exist and are
unique; it is not differentiable where the active bound switches, which only
lowers the local order of RK4 at those instants.

On the cycle ``v_r = mu rho`` and ``|omega_r| = mu``; with ``v_max >= mu rho`` and
``omega_max >= mu`` the governor is inactive there and the period is unchanged.
Lower bounds are allowed: the cycle is then traversed at the bounded speed.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ringnav.core.elementary import maximum, minimum, select
from ringnav.core.errors import require_positive
from ringnav.references.base import FloatArray, ReferenceSignals
from ringnav.references.ring import Ring
from ringnav.references.vdp import VanDerPol

_TINY = 1e-300


def governor_scale(v_r: Any, omega_r: Any, v_max: Any, omega_max: Any) -> Any:
    """``lambda = min(1, v_max / v_r, omega_max / |omega_r|)``; a bound ``<= 0`` is off.

    Floats or arrays (element-wise); THE formula of the governor. ``v_r`` and
    ``omega_r`` are the ungoverned speed (19) and turn rate (21) at the state.
    """
    lam = minimum(1.0, select(v_max > 0.0, v_max / maximum(v_r, _TINY), 1.0))
    return minimum(lam, select(omega_max > 0.0, omega_max / maximum(abs(omega_r), _TINY), 1.0))


@dataclass(frozen=True, slots=True, kw_only=True)
class GovernedVanDerPol:
    """The modified Van der Pol reference (14)-(16), (19), (21), re-timed to bounded speed.

    Parameters
    ----------
    oscillator : VanDerPol
        The oscillator whose path is kept.
    v_max : float or None
        Bound on the reference speed, m/s (> 0); None: no speed bound.
    omega_max : float or None
        Bound on the reference turn rate, rad/s (> 0); None: no turn-rate bound.
        With both None the governor is the identity.
    """

    oscillator: VanDerPol
    v_max: float | None = None
    omega_max: float | None = None

    def __post_init__(self) -> None:
        if self.v_max is not None:
            require_positive("v_max", self.v_max)
        if self.omega_max is not None:
            require_positive("omega_max", self.omega_max)

    @property
    def ring(self) -> Ring:
        """The oscillator's ring (the governor keeps its path)."""
        return self.oscillator.ring

    @property
    def state_dim(self) -> int:
        """The state is the oscillator's ``(x_r, y_r)``."""
        return 2

    def initial_state(self, x0: float, y0: float) -> FloatArray:
        """The oscillator's start state (the centre is refused)."""
        return self.oscillator.initial_state(x0, y0)

    def time_scale(self, state: FloatArray) -> FloatArray:
        """``lambda = min(1, v_max / v_r, omega_max / |omega_r|)`` at ``state``, in (0, 1]."""
        v_r = self.oscillator.speed(state) if self.v_max is not None else None
        w_r = self.oscillator.turn_rate(state) if self.omega_max is not None else None
        return self._scale(state.shape[:-1], v_r, w_r)

    def _scale(
        self, shape: tuple[int, ...], v_r: FloatArray | None, w_r: FloatArray | None
    ) -> FloatArray:
        lam = governor_scale(
            1.0 if v_r is None else v_r,
            1.0 if w_r is None else w_r,
            self.v_max or 0.0,
            self.omega_max or 0.0,
        )
        return np.asarray(np.broadcast_to(lam, shape), dtype=np.float64)

    def rhs(self, t: float | FloatArray, state: FloatArray) -> FloatArray:
        """``lambda * f``: the field (14)-(15) re-timed."""
        f = self.oscillator.rhs(t, state)
        v_r = np.hypot(f[..., 0], f[..., 1])
        w_r = self.oscillator.turn_rate(state) if self.omega_max is not None else None
        return np.asarray(self._scale(state.shape[:-1], v_r, w_r)[..., None] * f)

    def signals(self, t: float | FloatArray, state: FloatArray) -> ReferenceSignals:
        """Position and heading of the oscillator; speed and turn rate scaled by lambda."""
        sig = self.oscillator.signals(t, state)
        lam = self._scale(state.shape[:-1], sig.v_r, sig.omega_r)
        return ReferenceSignals(
            x_r=sig.x_r,
            y_r=sig.y_r,
            theta_r=sig.theta_r,
            v_r=np.asarray(lam * sig.v_r),
            omega_r=np.asarray(lam * sig.omega_r),
        )

    def normalize(self, state: FloatArray) -> FloatArray:
        """Identity, as for the oscillator."""
        return state
