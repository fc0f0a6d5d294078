"""Kanayama's tracking law: the smooth baseline on the same reference.

Kanayama, Kimura, Miyazaki and Noguchi, "A stable tracking control method for an
autonomous mobile robot", Proc. IEEE ICRA 1990, pp. 384-389. With the body-frame
errors (22),

    v     = v_r cos(e3) + Kx e1,
    omega = omega_r + v_r (Ky e2 + Ktheta sin(e3)).

Against (26)-(27) it has no ``ks sign(e1)`` term and its heading term is scaled
by ``v_r``. Run on the Van der Pol reference it shows what the reference alone
does for the entry, without the sliding term.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ringnav.controllers.base import Memoryless
from ringnav.controllers.errors import E1, E2, E3
from ringnav.core.errors import require_fields
from ringnav.references.base import FloatArray, ReferenceSignals


@dataclass(frozen=True, slots=True, kw_only=True)
class KanayamaController(Memoryless):
    """Kanayama et al. (1990) tracking law; all gains must be positive.

    Parameters
    ----------
    kx : float
        Gain on the along-track error e1, 1/s.
    ky : float
        Gain on the cross-track error e2, rad/m^2 (multiplies ``v_r e2``).
    ktheta : float
        Heading gain, rad/m (multiplies ``v_r sin e3``).
    """

    kx: float
    ky: float
    ktheta: float

    def __post_init__(self) -> None:
        require_fields(self, positive=("kx", "ky", "ktheta"))

    def __call__(self, q: FloatArray, e: FloatArray, ref: ReferenceSignals, h: float) -> FloatArray:
        """Inputs ``(..., 2)`` = (v, omega)."""
        del q, h
        v = ref.v_r * np.cos(e[..., E3]) + self.kx * e[..., E1]
        w = ref.omega_r + ref.v_r * (self.ky * e[..., E2] + self.ktheta * np.sin(e[..., E3]))
        return np.stack((v, w), axis=-1)

    def lyapunov(self, e: FloatArray) -> FloatArray:
        """Kanayama's ``V = (e1^2 + e2^2)/2 + (1 - cos e3)/Ky``.

        Along the continuous loop ``dV/dt = -Kx e1^2 - v_r (Ktheta/Ky) sin^2 e3 <= 0``.
        """
        return np.asarray(
            0.5 * e[..., E1] ** 2 + 0.5 * e[..., E2] ** 2 + (1.0 - np.cos(e[..., E3])) / self.ky
        )
