"""Body-frame tracking errors, eq. (22)."""

from __future__ import annotations

import numpy as np

from ringnav.angles import wrap
from ringnav.plants.unicycle import THETA, X, Y
from ringnav.references.base import FloatArray

E1, E2, E3 = 0, 1, 2


def body_frame_errors(
    q: FloatArray, x_r: FloatArray, y_r: FloatArray, theta_r: FloatArray
) -> FloatArray:
    """Tracking errors (22) in the robot's body frame.

    ``e1 = cos(theta) dx + sin(theta) dy`` (along the robot's heading),
    ``e2 = -sin(theta) dx + cos(theta) dy`` (to its left),
    ``e3 = theta_r - theta`` wrapped to (-pi, pi], with ``d = (x_r - x, y_r - y)``.

    Parameters
    ----------
    q : array (..., 3)
        Robot pose ``(x, y, theta)``.
    x_r, y_r, theta_r : arrays (...)
        Reference pose.

    Returns
    -------
    array (..., 3)
        ``(e1, e2, e3)`` in m, m, rad.
    """
    dx = x_r - q[..., X]
    dy = y_r - q[..., Y]
    c = np.cos(q[..., THETA])
    s = np.sin(q[..., THETA])
    return np.stack((c * dx + s * dy, -s * dx + c * dy, wrap(theta_r - q[..., THETA])), axis=-1)
