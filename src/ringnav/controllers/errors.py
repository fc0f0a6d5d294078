"""Body-frame tracking errors, eq. (22)."""

from __future__ import annotations

from typing import Any

import numpy as np

from ringnav.core.elementary import sincos, wrap
from ringnav.plants.unicycle import THETA, X, Y
from ringnav.references.base import FloatArray

E1, E2, E3 = 0, 1, 2


def tracking_errors(
    x: Any, y: Any, theta: Any, x_r: Any, y_r: Any, theta_r: Any
) -> tuple[Any, Any, Any]:
    """``(e1, e2, e3)`` of (22) for floats or arrays (element-wise); THE formula of (22)."""
    dx = x_r - x
    dy = y_r - y
    s, c = sincos(theta)
    return c * dx + s * dy, -s * dx + c * dy, wrap(theta_r - theta)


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
    return np.stack(
        tracking_errors(q[..., X], q[..., Y], q[..., THETA], x_r, y_r, theta_r), axis=-1
    )
