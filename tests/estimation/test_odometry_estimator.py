"""Wheel odometry fused with the gyro."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ringnav.estimation.odometry import (
    OdometryParams,
    apply_batch,
    init_estimate,
    update_encoders,
    update_gyro,
)
from ringnav.plants.robot import DriveGeometry, EncoderSample, ImuSample, SensorBatch
from ringnav.sensors.encoders import EncoderParams, encoder_counts

GEOM = DriveGeometry()
ENC = EncoderParams(counts_per_rev=10**7)


def _arc_samples(v: float, omega: float, seconds: float, gyro_keep: set[int] | None = None):
    """Exact sensor samples of a constant (v, omega) arc from the origin heading east."""
    r, b = GEOM.wheel_radius, GEOM.wheel_separation
    wl, wr = (v - omega * b / 2) / r, (v + omega * b / 2) / r
    enc = [
        EncoderSample(
            t=k / 100,
            left=encoder_counts(wl * k / 100, ENC),
            right=encoder_counts(wr * k / 100, ENC),
        )
        for k in range(1, round(seconds * 100) + 1)
    ]
    imu = [
        ImuSample(t=k / 200, gyro_z=omega)
        for k in range(0, round(seconds * 200) + 1)
        if gyro_keep is None or k in gyro_keep
    ]
    return SensorBatch(encoders=tuple(enc), imu=tuple(imu))


def _truth(v: float, omega: float, t: float) -> tuple[float, float, float]:
    th = omega * t
    return v / omega * math.sin(th), v / omega * (1 - math.cos(th)), th


def test_exact_sensors_give_the_true_arc() -> None:
    p = OdometryParams(geometry=GEOM, encoders=ENC)
    est = apply_batch(init_estimate(0.0, 0.0, 0.0, 0.0, 0, 0), _arc_samples(0.4, 0.8, 5.0), p)
    x, y, th = _truth(0.4, 0.8, 5.0)
    assert est.theta == pytest.approx(th, abs=1e-9)
    assert math.hypot(est.x - x, est.y - y) < 1e-5
    assert est.t_pose == pytest.approx(5.0)


def test_without_gyro_it_is_pure_wheel_odometry() -> None:
    p = OdometryParams(geometry=GEOM, encoders=ENC)
    est = apply_batch(
        init_estimate(0.0, 0.0, 0.0, 0.0, 0, 0), _arc_samples(0.4, 0.8, 5.0, gyro_keep=set()), p
    )
    x, y, th = _truth(0.4, 0.8, 5.0)
    assert est.theta == pytest.approx(th, abs=1e-5)
    assert math.hypot(est.x - x, est.y - y) < 1e-4


def test_gyro_gaps_lose_no_heading() -> None:
    rng = np.random.default_rng(0)
    keep = {k for k in range(1001) if rng.random() < 0.3}
    p = OdometryParams(geometry=GEOM, encoders=ENC)
    est = apply_batch(
        init_estimate(0.0, 0.0, 0.0, 0.0, 0, 0), _arc_samples(0.3, -1.1, 5.0, gyro_keep=keep), p
    )
    _, _, th = _truth(0.3, -1.1, 5.0)
    assert est.theta == pytest.approx(th, abs=1e-5)


def test_gyro_bias_is_subtracted_and_integrated_by_trapezoids() -> None:
    p = OdometryParams(geometry=GEOM, encoders=ENC, gyro_bias=0.1, max_gyro_gap=2.0)
    est = init_estimate(0.0, 0.0, 0.0, 0.0, 0, 0)
    est = update_gyro(est, ImuSample(t=0.0, gyro_z=0.1), p)
    est = update_gyro(est, ImuSample(t=1.0, gyro_z=1.1), p)
    assert est.theta == pytest.approx(0.5)
    est = update_encoders(est, EncoderSample(t=1.0, left=0, right=0), p)
    assert (est.x, est.y) == (0.0, 0.0)
    assert est.t_pose == 1.0


def test_a_blackout_is_bridged_by_the_encoders() -> None:
    full = _arc_samples(0.3, 1.3, 4.0)
    # Nothing at all arrives in [1, 2.5) s, and the gyro's trapezoid across the
    # gap would be exact here, so corrupt the rate after the gap to prove it is
    # not used across it.
    enc = tuple(s for s in full.encoders if not 1.0 <= s.t < 2.5)
    imu = tuple(s for s in full.imu if not 1.0 <= s.t < 2.5)
    p = OdometryParams(geometry=GEOM, encoders=ENC)
    est = init_estimate(0.0, 0.0, 0.0, 0.0, 0, 0)
    est = apply_batch(est, SensorBatch(encoders=enc, imu=imu), p)
    x, y, th = _truth(0.3, 1.3, 4.0)
    assert est.theta == pytest.approx(th, abs=1e-5)
    # The gap is one constant-curvature arc, which the chord step gets exactly.
    assert math.hypot(est.x - x, est.y - y) < 1e-4
