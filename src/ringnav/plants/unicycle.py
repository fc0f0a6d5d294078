"""The perturbed unicycle (1)-(3)."""

from __future__ import annotations

import numpy as np

from ringnav.references.base import FloatArray

X, Y, THETA = 0, 1, 2
V, OMEGA = 0, 1
D1, D2 = 0, 1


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
    speed = u[..., V] + d[..., D1]
    theta = q[..., THETA]
    return np.stack(
        (speed * np.cos(theta), speed * np.sin(theta), u[..., OMEGA] + d[..., D2]), axis=-1
    )
