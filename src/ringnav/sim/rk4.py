"""Classical Runge-Kutta step for the inter-sample integration."""

from __future__ import annotations

from collections.abc import Callable

from ringnav.references.base import FloatArray

Rhs = Callable[[float, FloatArray], FloatArray]


def rk4_step(f: Rhs, t: float, z: FloatArray, h: float) -> FloatArray:
    """One fourth-order Runge-Kutta step of ``dz/dt = f(t, z)`` from ``t`` to ``t + h``.

    Local error O(h^5): at the default 1 ms it is far below the sampling effects
    being studied. ``z`` may carry batch axes in front.
    """
    k1 = f(t, z)
    k2 = f(t + 0.5 * h, z + (0.5 * h) * k1)
    k3 = f(t + 0.5 * h, z + (0.5 * h) * k2)
    k4 = f(t + h, z + h * k3)
    return z + (h / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)
