"""Classical Runge-Kutta step for the inter-sample integration.

The tableau is written once, in :func:`rk4_stage_times`, :func:`rk4_half`,
:func:`rk4_full` and :func:`rk4_combine`: plain arithmetic on floats or
arrays. :func:`rk4_step` drives them with a Python right-hand side; the batch
kernels call the same four with their compiled stage derivatives.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from ringnav.references.base import FloatArray

Rhs = Callable[[float, FloatArray], FloatArray]


def rk4_stage_times(t: Any, h: Any) -> tuple[Any, Any]:
    """The two new stage times of a step from ``t``: ``t + h/2`` (stages 2, 3) and ``t + h``."""
    return t + 0.5 * h, t + h


def rk4_half(z: Any, k: Any, h: Any) -> Any:
    """The argument of stages 2 and 3: ``z + (h/2) k``."""
    return z + (0.5 * h) * k


def rk4_full(z: Any, k: Any, h: Any) -> Any:
    """The argument of stage 4: ``z + h k``."""
    return z + h * k


def rk4_combine(z: Any, k1: Any, k2: Any, k3: Any, k4: Any, h: Any) -> Any:
    """The step's result ``z + h/6 (k1 + 2 k2 + 2 k3 + k4)``."""
    return z + (h / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)


def rk4_step(f: Rhs, t: float, z: FloatArray, h: float) -> FloatArray:
    """One fourth-order Runge-Kutta step of ``dz/dt = f(t, z)`` from ``t`` to ``t + h``.

    Local error O(h^5): at the default 1 ms it is far below the sampling effects
    being studied. ``z`` may carry batch axes in front.
    """
    t_mid, t_end = rk4_stage_times(t, h)
    k1 = f(t, z)
    k2 = f(t_mid, rk4_half(z, k1, h))
    k3 = f(t_mid, rk4_half(z, k2, h))
    k4 = f(t_end, rk4_full(z, k3, h))
    return rk4_combine(z, k1, k2, k3, k4, h)
