"""The covariance of the odometry + gyro estimate, from the sensor models it fuses.

The estimator (:mod:`ringnav.estimation.odometry`) has no filter and no
covariance of its own; this module gives it one from first principles, so that
``nav_msgs/Odometry`` carries a number a consumer (an EKF, a planner) can use.
The model follows the estimator's structure:

* **Distance from the encoders.** One count is a wheel arc ``q = r 2 pi / cpr``.
  A displacement between two quantized readings of a wheel is off by the
  difference of two quantization errors, each uniform on ``[0, q)``: variance
  ``q**2 / 6``; the mean of the two wheels, ``ds``, has ``q**2 / 12``. Each
  interval of the pose track adds that much along the heading (successive
  quantization errors telescope, so this over-states the growth a little:
  a conservative bound).
* **Heading from the gyro.** A sample of the white rate noise has standard
  deviation ``sigma = density sqrt(rate / 2)`` (bandwidth at Nyquist, as in
  :mod:`ringnav.sensors.imu`) plus the LSB's ``resolution / sqrt(12)``; the
  trapezoid integral over ``dt`` adds ``sigma**2 dt / rate`` to the heading
  variance (a random walk).
* **The calibrated bias.** The bias is the mean of ``calibration_time * rate``
  samples at rest, so it is off by ``sigma / sqrt(N)``, constant over the run:
  a heading error growing linearly in time. It is carried as a fourth state,
  so that its effect on heading and position is exact to first order.

Propagation over each interval of the estimated track ``(x, y, theta)`` is the
first-order (EKF) one: ``P <- F P F^T + G Q G^T`` with state ``(x, y, theta, b)``,
``F`` the Jacobian of ``x += ds cos(m), y += ds sin(m), theta += (g - b) dt`` at
the mid-interval heading ``m``. The start pose is known (as in the paper), so
``P(0)`` holds only the bias variance.

Twist covariance, for a twist averaged over a period ``T`` (the publish period):
``var(v_x) = q**2 / (12 T**2)`` (two quantized endpoints),
``var(omega_z) = sigma**2 / (rate T) + sigma_b**2``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ringnav.core.errors import require_fields, require_positive
from ringnav.plants.robot import DriveGeometry
from ringnav.references.base import FloatArray
from ringnav.sensors.encoders import EncoderParams
from ringnav.sensors.imu import GyroParams


@dataclass(frozen=True, slots=True, kw_only=True)
class OdometryNoise:
    """The noise figures the covariance is built from.

    Attributes
    ----------
    arc_per_count : float
        Wheel arc of one encoder count, m (> 0).
    gyro_sigma : float
        Standard deviation of one gyro sample's noise, rad/s (>= 0).
    gyro_rate : float
        Gyro samples per second, Hz (> 0).
    bias_sigma : float
        Standard deviation of the calibrated bias's residual, rad/s (>= 0).
    """

    arc_per_count: float
    gyro_sigma: float
    gyro_rate: float
    bias_sigma: float

    def __post_init__(self) -> None:
        require_fields(
            self, positive=("arc_per_count", "gyro_rate"), nonnegative=("gyro_sigma", "bias_sigma")
        )

    @property
    def ds_variance(self) -> float:
        """Variance of one interval's travelled distance, m^2."""
        return self.arc_per_count**2 / 12.0


def odometry_noise(
    geometry: DriveGeometry, encoders: EncoderParams, gyro: GyroParams, calibration_time: float
) -> OdometryNoise:
    """The noise figures of an estimator fed by these encoders and this gyro."""
    sigma = math.hypot(gyro.noise_density * math.sqrt(gyro.rate / 2.0), gyro.resolution / 12**0.5)
    n_cal = calibration_time * gyro.rate
    # no calibration: the bias is not removed at all, its spread is the sensor's
    bias = sigma / math.sqrt(n_cal) if n_cal >= 1 else gyro.bias_sigma
    return OdometryNoise(
        arc_per_count=geometry.wheel_radius * encoders.radians_per_count,
        gyro_sigma=sigma,
        gyro_rate=gyro.rate,
        bias_sigma=bias,
    )


def _planar_to_ros(p3: FloatArray) -> FloatArray:
    """A (x, y, yaw) covariance as the row-major 6x6 of (x, y, z, roll, pitch, yaw)."""
    out = np.zeros(36)
    idx = (0, 1, 5)
    for i, a in enumerate(idx):
        for j, b in enumerate(idx):
            out[6 * a + b] = p3[i, j]
    return out


class PoseCovariance:
    """The pose covariance propagated interval by interval, for a live estimator.

    :meth:`step` takes the estimate's pose before and after an interval of
    ``dt`` s; :attr:`ros` is the current covariance as ``nav_msgs/Odometry``
    wants it.
    """

    def __init__(self, noise: OdometryNoise) -> None:
        self.noise = noise
        self.p = np.zeros((4, 4))
        self.p[3, 3] = noise.bias_sigma**2
        self._gyro_q = noise.gyro_sigma**2 / noise.gyro_rate

    def step(
        self, dt: float, start: tuple[float, float, float], end: tuple[float, float, float]
    ) -> None:
        """Propagate over one interval from pose ``start`` to ``end`` (x, y, theta)."""
        mid = 0.5 * (start[2] + end[2])
        c, s = math.cos(mid), math.sin(mid)
        ds = c * (end[0] - start[0]) + s * (end[1] - start[1])
        f = np.eye(4)
        f[0, 2], f[1, 2], f[2, 3] = -ds * s, ds * c, -dt
        g = np.array([c, s, 0.0, 0.0])
        self.p = f @ self.p @ f.T + self.noise.ds_variance * np.outer(g, g)
        self.p[2, 2] += self._gyro_q * dt

    @property
    def ros(self) -> FloatArray:
        """The row-major 6x6 over (x, y, z, roll, pitch, yaw), shape (36,)."""
        return _planar_to_ros(self.p[:3, :3])


def pose_covariance(
    t: FloatArray, x: FloatArray, y: FloatArray, theta: FloatArray, noise: OdometryNoise
) -> FloatArray:
    """Covariance of the estimated pose at every sample, shape ``(n, 36)``.

    Each row is the row-major 6x6 matrix of ``nav_msgs/Odometry`` over
    ``(x, y, z, roll, pitch, yaw)``; z, roll and pitch are fixed by the planar
    motion and have zero variance.
    """
    t, x, y, theta = (np.asarray(a, dtype=np.float64) for a in (t, x, y, theta))
    out = np.zeros((t.size, 36))
    cov = PoseCovariance(noise)
    for k in range(t.size):
        out[k] = cov.ros
        if k + 1 < t.size:
            start = (float(x[k]), float(y[k]), float(theta[k]))
            cov.step(
                float(t[k + 1] - t[k]),
                start,
                (float(x[k + 1]), float(y[k + 1]), float(theta[k + 1])),
            )
    return out


def twist_covariance(noise: OdometryNoise, period: float) -> FloatArray:
    """Covariance of a twist averaged over ``period`` s, the row-major 6x6 (36,)."""
    require_positive("period", period)
    out = np.zeros(36)
    out[0] = noise.arc_per_count**2 / (12.0 * period**2)
    out[35] = noise.gyro_sigma**2 / (noise.gyro_rate * period) + noise.bias_sigma**2
    return out
