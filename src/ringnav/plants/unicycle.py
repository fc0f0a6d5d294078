"""The perturbed unicycle (1)-(3)."""

from __future__ import annotations

from typing import Any

import numpy as np

from ringnav.core.elementary import sincos
from ringnav.references.base import FloatArray

X, Y, THETA = 0, 1, 2
V, OMEGA = 0, 1
D1, D2 = 0, 1


def unicycle_field(theta: Any, v: Any, omega: Any, d1: Any, d2: Any) -> tuple[Any, Any, Any]:
    """``(dx/dt, dy/dt, dtheta/dt)`` of (1)-(3) for floats or arrays; THE formula of (1)-(3)."""
    speed = v + d1
    s, c = sincos(theta)
    return speed * c, speed * s, omega + d2


def unicycle_rhs(q: FloatArray, u: FloatArray, d: FloatArray) -> FloatArray:
    """Perturbed unicycle kinematics, eqs. (1)-(3).

    ``dx/dt = (v + d1) cos(theta)``, ``dy/dt = (v + d1) sin(theta)``,
    ``dtheta/dt = omega + d2``.

    Parameters
    ----------
    q : array (..., 3)
        Pose ``(x, y, theta)`` in m, m, rad.
    u : array (..., 2)
        Inputs ``(v, omega)`` in m/s, rad/s.
    d : array (..., 2)
        Matched disturbances ``(d1, d2)`` in m/s, rad/s.

    Returns
    -------
    array (..., 3)
        ``dq/dt``.
    """
    return np.stack(
        unicycle_field(q[..., THETA], u[..., V], u[..., OMEGA], d[..., D1], d[..., D2]), axis=-1
    )
