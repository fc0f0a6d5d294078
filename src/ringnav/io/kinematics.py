"""Body-frame rates of a sampled pose track, as a robot's odometry and IMU would report them.

A :class:`~ringnav.sim.trajectory.Trajectory` records poses at the control samples
and the inputs held from each sample to the next (zero-order hold). The functions
here recover from the poses alone what happened over each hold interval, so they
serve any plant (the kinematic unicycle (1)-(3), a physics model with slip):

- the twist in the body frame (REP-103: x forward, y left, z up),
- the specific force an accelerometer fixed to the body would measure.
"""

from __future__ import annotations

import numpy as np

from ringnav.references.base import FloatArray

#: Standard gravity, m/s^2: an accelerometer at rest on level ground reads +g on z.
STANDARD_GRAVITY = 9.80665


def _forward_difference(a: FloatArray, dt: FloatArray) -> FloatArray:
    """``(a[k+1] - a[k]) / dt[k]``; the last sample repeats the previous interval."""
    d = np.empty_like(a)
    d[:-1] = np.diff(a) / dt
    d[-1] = d[-2]
    return d


def body_twist(
    t: FloatArray, x: FloatArray, y: FloatArray, theta: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Mean body-frame twist ``(v_x, v_y, omega_z)`` over each sample interval.

    Over ``[t_k, t_k+1]`` the displacement is projected on the body axes at the
    mid-interval heading ``(theta_k + theta_k+1)/2``. For a unicycle (1)-(3) under a
    held input ``(v, omega)`` this gives ``v_x = (v + d1) sinc(dtheta/2)`` (relative
    error ``dtheta**2/24``), ``v_y = 0`` and ``omega_z = omega + d2`` exactly, when
    the disturbance is constant over the interval.

    Parameters
    ----------
    t : array (n,)
        Sample times, s (n >= 2, increasing).
    x, y : array (n,)
        Position, m.
    theta : array (n,)
        Continuous (unwrapped) heading, rad.

    Returns
    -------
    tuple of arrays (n,)
        ``v_x, v_y`` in m/s and ``omega_z`` in rad/s; the last sample repeats the
        last interval.
    """
    t, x, y, theta = (np.asarray(a, dtype=np.float64) for a in (t, x, y, theta))
    if t.ndim != 1 or t.size < 2:
        raise ValueError(f"need a single run with at least 2 samples, got t of shape {t.shape}")
    dt = np.diff(t)
    xd, yd = _forward_difference(x, dt), _forward_difference(y, dt)
    mid = np.empty_like(theta)
    mid[:-1] = 0.5 * (theta[:-1] + theta[1:])
    mid[-1] = mid[-2]
    c, s = np.cos(mid), np.sin(mid)
    return c * xd + s * yd, -s * xd + c * yd, _forward_difference(theta, dt)


def specific_force(
    t: FloatArray, v_x: FloatArray, v_y: FloatArray, omega_z: FloatArray, *, stride: int = 1
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Body-frame specific force ``(a_x, a_y, a_z)`` of a planar motion, m/s^2.

    ``a_x = dv_x/dt - omega_z v_y``, ``a_y = dv_y/dt + omega_z v_x`` (the
    derivative of the world-frame velocity expressed in the rotating body frame)
    and ``a_z = +g``. Under a zero-order hold the body speed jumps at every sample,
    so ``dv/dt`` is taken over ``stride`` samples (the period at which the IMU is
    published), a box average like an IMU's low-pass filter.

    Parameters
    ----------
    t : array (n,)
        Sample times, s.
    v_x, v_y, omega_z : array (n,)
        Body twist, e.g. from :func:`body_twist`.
    stride : int
        Differencing span in samples (>= 1).

    Returns
    -------
    tuple of arrays (n,)
    """
    if stride < 1:
        raise ValueError(f"stride must be >= 1, got {stride}")
    t = np.asarray(t, dtype=np.float64)
    n = t.size
    az = np.full(n, STANDARD_GRAVITY)
    if n < 3:  # one interval: no change of twist to see
        return -omega_z * v_y, omega_z * v_x, az
    # the twist of the last sample repeats the last interval's: difference up to n - 2
    last = n - 2
    stride = min(stride, last)
    hi = np.minimum(np.arange(n) + stride, last)
    lo = hi - stride
    span = t[hi] - t[lo]
    ax = (v_x[hi] - v_x[lo]) / span - omega_z * v_y
    ay = (v_y[hi] - v_y[lo]) / span + omega_z * v_x
    return ax, ay, az


def period_mean(a: FloatArray, stride: int) -> FloatArray:
    """Mean of ``a`` over each publish period ``[k, k + stride)``, at every sample ``k``.

    A message published at sample ``k`` then reports what happened until the
    next one (``stride`` samples later) instead of the value at one phase of it:
    a command that switches sign at every sample (the explicit sign of the
    sliding-mode law) averages to the speed the robot actually had. Near the end
    the window is shortened to the samples there are; NaN samples (no sensor
    reading in that sample) are left out, and a window of NaN only gives NaN.
    """
    if stride < 1:
        raise ValueError(f"stride must be >= 1, got {stride}")
    a = np.asarray(a, dtype=np.float64)
    if stride == 1:
        return a.copy()
    ok = np.isfinite(a)
    total = np.concatenate(([0.0], np.cumsum(np.where(ok, a, 0.0))))
    count = np.concatenate(([0], np.cumsum(ok)))
    lo = np.arange(a.size)
    hi = np.minimum(lo + stride, a.size)
    n = count[hi] - count[lo]
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(n > 0, (total[hi] - total[lo]) / n, np.nan)
