"""The sliding-mode controller as a closed-loop block, with its discrete-time sign modes.

The law (26)-(27) contains ``sign(e1)``. A sampled controller must choose a
value for it at each sample; three choices are offered:

``explicit``
    ``numpy.sign(e1)`` at the sample, as the paper's simulation and experiment
    do. It chatters with amplitude of order ``ks * h``.
``implicit``
    The backward-Euler (implicit) discretization of the set-valued sign
    (Acary and Brogliato 2010). Over one sampling period ``h`` the e1 dynamics
    (23) under (26) read ``e1+ = e1 + h (e2 omega - k1 e1+ - ks s)`` with
    ``s`` in ``Sign(e1+)``, whose unique solution is
    ``s = sat((e1 + h e2 omega) / (h ks))``,
    ``e1+ = (e1 + h e2 omega - h ks s) / (1 + h k1)``; the controller applies
    ``v = k1 e1+ + ks s + v_r cos(e3)``. When ``|e1 + h e2 omega| <= h ks`` it
    lands e1 on zero in one step without switching.
``saturation``
    The boundary-layer approximation ``sat(e1 / phi)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from ringnav.controllers.base import Memoryless
from ringnav.controllers.errors import E1, E2
from ringnav.controllers.sliding_mode import SlidingModeGains, lyapunov, speed_law, turn_rate_law
from ringnav.errors import ConfigError, require_choice, require_positive
from ringnav.references.base import FloatArray, ReferenceSignals

SignMode = Literal["explicit", "implicit", "saturation"]
SIGN_MODES: tuple[SignMode, ...] = ("explicit", "implicit", "saturation")


@dataclass(frozen=True, slots=True, kw_only=True)
class SlidingModeController(Memoryless):
    """Sampled-data implementation of (26)-(27).

    Parameters
    ----------
    gains : SlidingModeGains
        k1, k2, k3, ks.
    sign : {"explicit", "implicit", "saturation"}
        How ``sign(e1)`` is evaluated at a sample (see the module docstring).
    phi : float or None
        Boundary-layer width, m, for ``sign = "saturation"`` (> 0); unused otherwise.
    """

    gains: SlidingModeGains
    sign: SignMode = "explicit"
    phi: float | None = None

    def __post_init__(self) -> None:
        require_choice("controller.sign", self.sign, SIGN_MODES)
        if self.sign == "saturation":
            if self.phi is None:
                raise ConfigError(
                    "controller.phi", "must be set (> 0, in m) when controller.sign = 'saturation'"
                )
            require_positive("controller.phi", self.phi)

    def sign_value(
        self, e: FloatArray, omega: FloatArray, h: float
    ) -> tuple[FloatArray, FloatArray]:
        """Return ``(s, e1_used)``: the value used for sign(e1) and the e1 in the k1 term."""
        e1 = e[..., E1]
        if self.sign == "explicit":
            return np.sign(e1), e1
        if self.sign == "saturation":
            assert self.phi is not None
            return np.clip(e1 / self.phi, -1.0, 1.0), e1
        ks, k1 = self.gains.ks, self.gains.k1
        pred = e1 + h * e[..., E2] * omega
        band = h * ks
        s = np.clip(pred / band, -1.0, 1.0)
        # Inside the band e1+ is exactly 0 (not pred - band * (pred / band), which rounds).
        inside = np.abs(pred) <= band
        return s, np.where(inside, 0.0, (pred - band * s) / (1.0 + h * k1))

    def __call__(self, q: FloatArray, e: FloatArray, ref: ReferenceSignals, h: float) -> FloatArray:
        """Inputs ``(..., 2)`` = (v, omega) for errors ``e`` at a sample of period ``h``."""
        del q
        omega = turn_rate_law(e, ref.v_r, ref.omega_r, self.gains)
        s, e1_used = self.sign_value(e, omega, h)
        e_used = np.concatenate((e1_used[..., None], e[..., 1:]), axis=-1)
        v = speed_law(e_used, ref.v_r, s, self.gains)
        return np.stack((v, omega), axis=-1)

    def lyapunov(self, e: FloatArray) -> FloatArray:
        """The Lyapunov function (31) with this controller's k2."""
        return lyapunov(e, self.gains)
