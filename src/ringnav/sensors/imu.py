"""An MPU-6050-like IMU: yaw-rate gyro and planar accelerometer, noisy, biased, quantized.

Datasheet figures (InvenSense MPU-6000/6050 Product Specification rev. 3.4):
gyro rate-noise spectral density 0.005 deg/s/sqrt(Hz), sensitivity 131 LSB per
deg/s at the +-250 deg/s full scale; accelerometer noise density
400 micro-g/sqrt(Hz), 16384 LSB/g at +-2 g. The white-noise standard deviation
of one sample is ``density * sqrt(bandwidth)`` with the bandwidth taken as half
the sample rate (the digital low-pass filter set at Nyquist).

The zero-rate offset of an uncalibrated MPU-6050 is specified as +-20 deg/s;
the runtime calibrates it at rest (see :mod:`ringnav.runtime.calibration`). Each
run draws one constant bias from ``N(0, bias_sigma)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ringnav.core.errors import require_fields

DEG = math.pi / 180.0
G = 9.80665


@dataclass(frozen=True, slots=True, kw_only=True)
class GyroParams:
    """The z-axis gyro.

    Parameters
    ----------
    rate : float
        Samples per second, Hz (> 0). Default 200.
    noise_density : float
        rad/s/sqrt(Hz) (>= 0). Default 0.005 deg/s/sqrt(Hz).
    bias_sigma : float
        Standard deviation of the per-run constant bias, rad/s (>= 0). Default 1 deg/s.
    full_scale : float
        Saturation, rad/s (> 0). Default 250 deg/s.
    resolution : float
        One LSB, rad/s (>= 0; 0 disables quantization). Default 1/131 deg/s.
    """

    rate: float = 200.0
    noise_density: float = 0.005 * DEG
    bias_sigma: float = 1.0 * DEG
    full_scale: float = 250.0 * DEG
    resolution: float = DEG / 131.0

    def __post_init__(self) -> None:
        require_fields(
            self,
            positive=("rate", "full_scale"),
            nonnegative=("noise_density", "bias_sigma", "resolution"),
        )

    @property
    def sigma(self) -> float:
        """Per-sample white-noise standard deviation, rad/s."""
        return self.noise_density * math.sqrt(0.5 * self.rate)


@dataclass(frozen=True, slots=True, kw_only=True)
class AccelParams:
    """The planar (x, y) accelerometer; off by default (the estimator does not use it).

    Parameters
    ----------
    enabled : bool
    noise_density : float
        m/s^2/sqrt(Hz) (>= 0). Default 400 micro-g/sqrt(Hz).
    full_scale : float
        m/s^2 (> 0). Default 2 g.
    resolution : float
        m/s^2 (>= 0). Default 1/16384 g.

    It is sampled together with the gyro, at the gyro's rate.
    """

    enabled: bool = False
    noise_density: float = 400e-6 * G
    full_scale: float = 2.0 * G
    resolution: float = G / 16384.0

    def __post_init__(self) -> None:
        require_fields(self, positive=("full_scale",), nonnegative=("noise_density", "resolution"))

    def sigma(self, rate: float) -> float:
        """Per-sample white-noise standard deviation at ``rate`` Hz, m/s^2."""
        return self.noise_density * math.sqrt(0.5 * rate)


def quantize(value: float, resolution: float, full_scale: float) -> float:
    """Round to the nearest LSB and saturate at +-full_scale (what the ADC reports)."""
    v = min(max(value, -full_scale), full_scale)
    if resolution > 0.0:
        v = round(v / resolution) * resolution
    return v


class NoiseStream:
    """Standard normal draws from a seeded generator, fetched in blocks for speed.

    The sequence is that of ``rng.standard_normal`` block after block, so a run
    is reproducible from its seed.
    """

    def __init__(self, rng: np.random.Generator, block: int = 4096) -> None:
        self._rng = rng
        self._block = block
        self._buf = rng.standard_normal(block)
        self._i = 0

    def next(self) -> float:
        """One N(0, 1) draw."""
        if self._i >= self._block:
            self._buf = self._rng.standard_normal(self._block)
            self._i = 0
        x = float(self._buf[self._i])
        self._i += 1
        return x
