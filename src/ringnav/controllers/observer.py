"""The implicit sliding-mode law with a one-step estimate of the unknown e1 drift.

The implicit sign (``SlidingModeController(sign="implicit")``) predicts the
next ``e1`` from the known part of its dynamics, ``e2 omega``, and lands the
prediction on zero. What it cannot know over a period -- the disturbance part
``e2 d2 - d1`` of (S1) in ``docs/SLIDING-MODE.md`` and the motion of ``e2``,
``e3``, ``v_r`` within the period -- is left as a steady ``|e1|`` of order
``h max|d1|``.

This controller measures that unknown drift from its own prediction error and
feeds it into the next prediction. With ``delta`` the unknown part of de1/dt,

    r_k      = e1_k - e1+_{k-1}                  (what the last prediction missed)
    delta_k  = delta_{k-1} + lam * r_k / h        (observer, gain 0 < lam < 2)
    p_k      = e1_k + h (e2 omega + delta_k)
    s_k      = sat(p_k / (h ks)),   e1+_k = (p_k - h ks s_k) / (1 + h k1)
    v_k      = k1 e1+_k + ks s_k + v_r cos(e3)

For ``lam = 1`` the estimate is dead-beat (``delta_k`` is the last period's mean
drift), so for a smooth disturbance the residual ``e1`` is the change of the
drift over one period: ``O(h^2)`` instead of ``O(h)``. The compensation goes
through ``s`` and so stays within the switching authority ``ks``. The
prediction assumes the commanded ``v`` is applied: with input limits that bind,
the limit is learnt as drift.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ringnav.controllers.errors import E1, E2, E3
from ringnav.controllers.law import implicit_projection
from ringnav.controllers.sliding_mode import SlidingModeGains, lyapunov, omega_input, v_input
from ringnav.core.elementary import select
from ringnav.core.errors import ConfigError, require_positive
from ringnav.references.base import FloatArray, ReferenceSignals


def observer_inputs(
    e1: Any, e2: Any, e3: Any, v_r: Any, omega_r: Any, k1: Any, k2: Any, k3: Any, ks: Any,
    gain: Any, h: Any, drift: Any, predicted: Any,
) -> tuple[Any, Any, Any, Any]:  # fmt: skip
    """``(v, omega, drift, e1+)`` of one sample of the observer law (module docstring).

    Floats or arrays (element-wise); THE formula of the observer. ``drift`` and
    ``predicted`` (the last sample's ``e1+``, NaN before the first) are the state
    in, the returned ``drift`` and ``e1+`` the state out.
    """
    miss = e1 - predicted
    drift = select(miss != miss, drift, drift + gain * miss / h)  # no prediction yet: keep
    omega = omega_input(e2, e3, v_r, omega_r, k2, k3)
    s, e1_next = implicit_projection(e1 + h * (e2 * omega + drift), k1, ks, h)
    return v_input(e1_next, e3, v_r, s, k1, ks), omega, drift, e1_next


@dataclass(frozen=True, slots=True, kw_only=True)
class DriftEstimate:
    """State of :class:`ImplicitWithObserver` (batch-shaped arrays).

    Attributes
    ----------
    drift : array
        Estimated unknown part of de1/dt, m/s.
    predicted_e1 : array
        The ``e1`` this sample was predicted to have, m (NaN before the first one).
    """

    drift: FloatArray
    predicted_e1: FloatArray


@dataclass(frozen=True, slots=True, kw_only=True)
class ImplicitWithObserver:
    """Implicit sliding-mode law (26)-(27) with a drift observer (module docstring).

    Parameters
    ----------
    gains : SlidingModeGains
        k1, k2, k3, ks.
    observer_gain : float
        ``lam`` in (0, 2): 1 is dead-beat; smaller values filter measurement
        noise in ``e1`` (the estimate divides it by ``h``).
    """

    gains: SlidingModeGains
    observer_gain: float

    def __post_init__(self) -> None:
        require_positive("observer_gain", self.observer_gain)
        if not self.observer_gain < 2.0:
            raise ConfigError(
                "observer_gain",
                f"must be in (0, 2) for a stable observer, got {self.observer_gain!r}",
            )

    def init(self, batch_shape: tuple[int, ...]) -> DriftEstimate:
        """No drift estimated yet, no prediction to compare with."""
        return DriftEstimate(drift=np.zeros(batch_shape), predicted_e1=np.full(batch_shape, np.nan))

    def step(
        self, q: FloatArray, e: FloatArray, ref: ReferenceSignals, h: float, state: object
    ) -> tuple[FloatArray, DriftEstimate]:
        """Inputs ``(..., 2)`` and the updated estimate."""
        del q
        assert isinstance(state, DriftEstimate)
        g = self.gains
        v, omega, drift, e1_next = observer_inputs(
            e[..., E1], e[..., E2], e[..., E3], ref.v_r, ref.omega_r, g.k1, g.k2, g.k3, g.ks,
            self.observer_gain, h, state.drift, state.predicted_e1,
        )  # fmt: skip
        u = np.stack((v, omega), axis=-1)
        return u, DriftEstimate(drift=np.asarray(drift), predicted_e1=np.asarray(e1_next))

    def lyapunov(self, e: FloatArray) -> FloatArray:
        """The Lyapunov function (31)."""
        return lyapunov(e, self.gains)
