"""The estimator's covariance: closed forms of the noise model on simple tracks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ringnav.core.errors import ConfigError
from ringnav.estimation.covariance import (
    OdometryNoise,
    odometry_noise,
    pose_covariance,
    twist_covariance,
)
from ringnav.plants.robot import DriveGeometry
from ringnav.sensors.encoders import EncoderParams
from ringnav.sensors.imu import GyroParams


def test_noise_from_the_sensor_models() -> None:
    gyro = GyroParams(resolution=0.0)
    noise = odometry_noise(DriveGeometry(), EncoderParams(), gyro, calibration_time=2.0)
    assert noise.arc_per_count == pytest.approx(0.066 * 2 * math.pi / 1320)
    sigma = gyro.noise_density * math.sqrt(100.0)  # density x sqrt(Nyquist bandwidth)
    assert noise.gyro_sigma == pytest.approx(sigma)
    assert noise.bias_sigma == pytest.approx(sigma / math.sqrt(400))  # mean of 2 s x 200 Hz
    uncal = odometry_noise(DriveGeometry(), EncoderParams(), gyro, calibration_time=0.0)
    assert uncal.bias_sigma == gyro.bias_sigma
    with pytest.raises(ConfigError, match="gyro_rate"):
        OdometryNoise(arc_per_count=1e-4, gyro_sigma=0.0, gyro_rate=0.0, bias_sigma=0.0)


def test_standing_still_heading_random_walk_and_bias() -> None:
    t = np.linspace(0.0, 10.0, 501)
    zeros = np.zeros_like(t)
    noise = OdometryNoise(arc_per_count=1e-4, gyro_sigma=0.01, gyro_rate=200.0, bias_sigma=0.002)
    cov = pose_covariance(t, zeros, zeros, zeros, noise).reshape(-1, 6, 6)
    expected = noise.gyro_sigma**2 / noise.gyro_rate * t + noise.bias_sigma**2 * t**2
    np.testing.assert_allclose(cov[:, 5, 5], expected, rtol=1e-9, atol=1e-18)
    # no motion: the heading's uncertainty does not move the position
    np.testing.assert_allclose(cov[:, 0, 0], np.arange(t.size) * noise.ds_variance, rtol=1e-12)
    np.testing.assert_array_equal(cov[:, 1, 1], 0.0)


def test_straight_line_heading_error_spreads_sideways() -> None:
    """Driving along x at speed u, a bias error b moves y by -u b t^2 / 2 (to first order)."""
    t = np.linspace(0.0, 4.0, 401)
    u = 0.5
    noise = OdometryNoise(arc_per_count=1e-12, gyro_sigma=0.0, gyro_rate=200.0, bias_sigma=0.01)
    cov = pose_covariance(t, u * t, np.zeros_like(t), np.zeros_like(t), noise).reshape(-1, 6, 6)
    h = t[1] - t[0]
    # sum over intervals of ds * theta_error(t_k) = u h * sum(b t_k) -> u b (t^2 - t h) / 2
    y_sd = u * noise.bias_sigma * (t**2 - t * h) / 2
    np.testing.assert_allclose(cov[:, 1, 1], y_sd**2, rtol=1e-9, atol=1e-20)
    assert np.all(cov[:, 0, 0] < 1e-20)


def test_twist_covariance() -> None:
    noise = OdometryNoise(arc_per_count=3e-4, gyro_sigma=0.01, gyro_rate=200.0, bias_sigma=0.001)
    c = twist_covariance(noise, 0.02).reshape(6, 6)
    assert c[0, 0] == pytest.approx(3e-4**2 / 12 / 0.02**2)
    assert c[5, 5] == pytest.approx(0.01**2 / (200 * 0.02) + 0.001**2)
    assert np.count_nonzero(c) == 2
    with pytest.raises(ConfigError, match="period"):
        twist_covariance(noise, 0.0)
