"""The robust sliding-mode tracking law (26)-(27) and its Lyapunov function (31)-(32)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ringnav.controllers.errors import E1, E2, E3
from ringnav.core.elementary import cos, sin
from ringnav.core.errors import require_positive
from ringnav.references.base import FloatArray


@dataclass(frozen=True, slots=True, kw_only=True)
class SlidingModeGains:
    """Gains of (26)-(27); all must be positive (Theorem 2).

    Parameters
    ----------
    k1 : float
        Proportional gain on e1, 1/s.
    k2 : float
        Lateral gain, rad/m^2 (multiplies ``v_r * e2``).
    k3 : float
        Heading gain, rad/s.
    ks : float
        Switching gain, m/s; must exceed the disturbance bound D for (34).
    """

    k1: float
    k2: float
    k3: float
    ks: float

    def __post_init__(self) -> None:
        for name in ("k1", "k2", "k3", "ks"):
            require_positive(name, getattr(self, name))


def omega_input(e2: Any, e3: Any, v_r: Any, omega_r: Any, k2: Any, k3: Any) -> Any:
    """(27) on floats or arrays: ``omega_r + k2 v_r e2 + k3 sin(e3)``. THE formula of (27)."""
    return omega_r + k2 * v_r * e2 + k3 * sin(e3)


def v_input(e1: Any, e3: Any, v_r: Any, sign_e1: Any, k1: Any, ks: Any) -> Any:
    """(26) on floats or arrays: ``k1 e1 + ks sign_e1 + v_r cos(e3)``. THE formula of (26)."""
    return k1 * e1 + ks * sign_e1 + v_r * cos(e3)


def lyapunov_value(e1: Any, e2: Any, e3: Any, k2: Any) -> Any:
    """(31) on floats or arrays: ``e1^2/2 + e2^2/2 + (1 - cos e3)/k2``. THE formula of (31)."""
    return 0.5 * e1**2 + 0.5 * e2**2 + (1.0 - cos(e3)) / k2


def turn_rate_law(
    e: FloatArray, v_r: FloatArray, omega_r: FloatArray, gains: SlidingModeGains
) -> FloatArray:
    """Angular velocity input (27): ``omega = omega_r + k2 v_r e2 + k3 sin(e3)``."""
    return np.asarray(omega_input(e[..., E2], e[..., E3], v_r, omega_r, gains.k2, gains.k3))


def speed_law(
    e: FloatArray, v_r: FloatArray, sign_e1: FloatArray, gains: SlidingModeGains
) -> FloatArray:
    """Linear velocity input (26): ``v = k1 e1 + ks sign(e1) + v_r cos(e3)``.

    ``sign_e1`` is the value used for ``sign(e1)``: ``numpy.sign(e1)`` for the
    explicit law, or an element of [-1, 1] from a discretization of the set-valued
    sign (Filippov's equivalent control, an implicit scheme, a boundary layer).
    """
    return np.asarray(v_input(e[..., E1], e[..., E3], v_r, sign_e1, gains.k1, gains.ks))


def sliding_mode_law(
    e: FloatArray, v_r: FloatArray, omega_r: FloatArray, gains: SlidingModeGains
) -> FloatArray:
    """The law (26)-(27) with the explicit ``sign(e1)``; returns ``(..., 2)`` = (v, omega)."""
    v = speed_law(e, v_r, np.sign(e[..., E1]), gains)
    return np.stack((v, turn_rate_law(e, v_r, omega_r, gains)), axis=-1)


def lyapunov(e: FloatArray, gains: SlidingModeGains) -> FloatArray:
    """Lyapunov function (31): ``V = e1^2/2 + e2^2/2 + (1 - cos e3)/k2``."""
    return np.asarray(lyapunov_value(e[..., E1], e[..., E2], e[..., E3], gains.k2))


def lyapunov_rate(
    e: FloatArray, d: FloatArray, gains: SlidingModeGains, sign_e1: FloatArray | None = None
) -> FloatArray:
    """dV/dt along the closed loop of the plant (1)-(3) under (26)-(27): (32) with d -> -d.

    ``-ks |e1| - k1 e1^2 - (k3/k2) sin^2 e3 - e1 d1 - sin(e3) d2 / k2``; with
    ``sign_e1`` given, ``ks * e1 * sign_e1`` replaces ``ks |e1|``.

    Erratum. Differentiating (22) along (1)-(3) gives
    ``de1/dt = (omega + d2) e2 + v_r cos e3 - v - d1``,
    ``de2/dt = -(omega + d2) e1 + v_r sin e3`` and
    ``de3/dt = omega_r - omega - d2``: the disturbances enter (23) and (25) with the
    opposite sign to the paper's, and d2 also enters (23)-(24), where its two terms
    cancel in dV/dt. (32) therefore holds with ``d -> -d``; the bounds (33)-(34),
    which use only ``|d1|, |d2| <= D``, are unchanged.
    """
    e1, e3 = e[..., E1], e[..., E3]
    sw = np.abs(e1) if sign_e1 is None else e1 * sign_e1
    s3 = np.sin(e3)
    return np.asarray(
        -gains.ks * sw
        - gains.k1 * e1**2
        - (gains.k3 / gains.k2) * s3**2
        - e1 * d[..., 0]
        - s3 * d[..., 1] / gains.k2
    )


def residual_set_excess(e: FloatArray, gains: SlidingModeGains, bound: float) -> FloatArray:
    """How far ``(e1, sin e3)`` lies outside the residual set of (34) for bound ``D``.

    The set is ``(ks - D)|e1| + k1 e1^2 + k3/(2 k2) sin^2 e3 <= D^2 / (2 k2 k3)``,
    where the right-hand side of (34) can be non-negative. Returns the left side
    minus the right side: ``<= 0`` inside the set.
    """
    e1, s3 = e[..., E1], np.sin(e[..., E3])
    lhs = (gains.ks - bound) * np.abs(e1) + gains.k1 * e1**2 + gains.k3 / (2 * gains.k2) * s3**2
    return np.asarray(lhs - bound**2 / (2 * gains.k2 * gains.k3))
