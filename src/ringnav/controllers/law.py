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
    ``v = k1 e1+ + ks s + v_r cos(e3)``. When ``|e1 + h e2 omega| <= h ks`` the
    predicted ``e1+`` is exactly zero, without switching; the ``e1`` the plant
    reaches at the next sample carries the disturbance and the ``O(h^2)``
    inter-sample drift the prediction leaves out (docs/SLIDING-MODE.md).
``saturation``
    The boundary-layer approximation ``sat(e1 / phi)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal, get_args

import numpy as np

from ringnav.controllers.base import Memoryless
from ringnav.controllers.errors import E1, E2
from ringnav.controllers.sliding_mode import (
    SlidingModeGains,
    lyapunov,
    omega_input,
    speed_law,
    turn_rate_law,
    v_input,
)
from ringnav.core.elementary import clip, select, sign
from ringnav.core.errors import ConfigError, require_choice, require_positive
from ringnav.references.base import FloatArray, ReferenceSignals

SignMode = Literal["explicit", "implicit", "saturation"]
#: The sign modes, from :data:`SignMode` (the choices of ``controller.sign``).
SIGN_MODES: tuple[SignMode, ...] = get_args(SignMode)
#: Integer codes of the sign modes, for code that selects the mode by number (the kernels).
SIGN_EXPLICIT, SIGN_IMPLICIT, SIGN_SATURATION = 0, 1, 2
SIGN_CODES: dict[str, int] = {
    "explicit": SIGN_EXPLICIT,
    "implicit": SIGN_IMPLICIT,
    "saturation": SIGN_SATURATION,
}
#: The codes :func:`sliding_mode_inputs` has a branch for (its ``select`` chain).
#: A registered code without a branch would fall through to ``explicit``; the
#: batch packer, the batch engine and the single-run kernel refuse it instead.
#: Add the branch, then its code here.
SIGN_BRANCHES: frozenset[int] = frozenset({SIGN_EXPLICIT, SIGN_IMPLICIT, SIGN_SATURATION})


def kernel_sign_code(mode: str) -> int:
    """The code of sign mode ``mode`` for a compiled kernel, refused (``controller.sign``)
    when :func:`sliding_mode_inputs` has no branch for it (it would run as ``explicit``)."""
    code = SIGN_CODES[mode]
    if code not in SIGN_BRANCHES:
        implemented = ", ".join(f"{c} ({k})" for k, c in SIGN_CODES.items() if c in SIGN_BRANCHES)
        raise ConfigError(
            "controller.sign",
            f"{mode!r} is registered with sign code {code}, which the law's kernel branch "
            f"(controllers.law.sliding_mode_inputs) does not implement (it takes {implemented}); "
            "add its branch and its code to controllers.law.SIGN_BRANCHES",
        )
    return code


def sign_explicit(e1: Any) -> Any:
    """``sign(e1)`` at the sample (floats or arrays)."""
    return sign(e1)


def sign_saturation(e1: Any, phi: Any) -> Any:
    """The boundary layer ``sat(e1 / phi)`` (floats or arrays)."""
    return clip(e1 / phi, -1.0, 1.0)


def implicit_projection(pred: Any, k1: Any, ks: Any, h: Any) -> tuple[Any, Any]:
    """``(s, e1+)`` of the implicit sign for the predicted ``pred = e1 + h (de1/dt without v)``.

    ``s = sat(pred / (h ks))``; ``e1+ = (pred - h ks s) / (1 + h k1)``, exactly 0
    inside the band (not ``pred - band * (pred / band)``, which rounds).
    """
    band = h * ks
    s = clip(pred / band, -1.0, 1.0)
    return s, select(abs(pred) <= band, 0.0, (pred - band * s) / (1.0 + h * k1))


def sign_implicit(e1: Any, e2: Any, omega: Any, k1: Any, ks: Any, h: Any) -> tuple[Any, Any]:
    """``(s, e1_used)`` of the backward-Euler sign over a period ``h`` (floats or arrays)."""
    return implicit_projection(e1 + h * e2 * omega, k1, ks, h)


def sliding_mode_inputs(
    e1: Any, e2: Any, e3: Any, v_r: Any, omega_r: Any, k1: Any, k2: Any, k3: Any, ks: Any,
    mode: Any, phi: Any, h: Any,
) -> tuple[Any, Any]:  # fmt: skip
    """``(v, omega)`` of (26)-(27) with the sign mode coded ``mode`` (:data:`SIGN_CODES`).

    Branch-free (every mode is evaluated and one is selected), so it serves a
    float, an array of members of mixed modes, and a SIMD lane alike. ``phi`` is
    used by ``saturation`` only, ``h`` (the control period) by ``implicit`` only.
    """
    omega = omega_input(e2, e3, v_r, omega_r, k2, k3)
    s_imp, e1_imp = sign_implicit(e1, e2, omega, k1, ks, h)
    implicit = mode == SIGN_IMPLICIT
    s = select(
        implicit,
        s_imp,
        select(mode == SIGN_SATURATION, sign_saturation(e1, phi), sign_explicit(e1)),
    )
    return v_input(select(implicit, e1_imp, e1), e3, v_r, s, k1, ks), omega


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
        require_choice("sign", self.sign, SIGN_MODES)
        if self.sign == "saturation":
            if self.phi is None:
                raise ConfigError(
                    "phi", "must be set (> 0, in m) when $sign = 'saturation'", mentions=("sign",)
                )
            require_positive("phi", self.phi)

    def sign_value(
        self, e: FloatArray, omega: FloatArray, h: float
    ) -> tuple[FloatArray, FloatArray]:
        """Return ``(s, e1_used)``: the value used for sign(e1) and the e1 in the k1 term."""
        e1 = e[..., E1]
        if self.sign == "explicit":
            return np.asarray(sign_explicit(e1)), e1
        if self.sign == "saturation":
            assert self.phi is not None
            return np.asarray(sign_saturation(e1, self.phi)), e1
        if self.sign == "implicit":
            s, e1_used = sign_implicit(e1, e[..., E2], omega, self.gains.k1, self.gains.ks, h)
            return np.asarray(s), np.asarray(e1_used)
        raise ConfigError(
            "sign", f"{self.sign!r} is a registered sign mode with no branch in sign_value"
        )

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
