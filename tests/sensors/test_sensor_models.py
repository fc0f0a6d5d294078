"""Encoder quantization and the MPU-6050-like gyro."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ringnav.core.errors import ConfigError
from ringnav.sensors.encoders import EncoderParams, encoder_counts
from ringnav.sensors.imu import DEG, GyroParams, NoiseStream, quantize


@given(
    angle=st.floats(-1e4, 1e4, allow_nan=False),
    cpr=st.integers(1, 100_000),
)
def test_encoder_quantization_error_is_below_one_count(angle: float, cpr: int) -> None:
    p = EncoderParams(counts_per_rev=cpr)
    n = encoder_counts(angle, p)
    err = angle - n * p.radians_per_count
    assert -1e-9 <= err < p.radians_per_count * (1 + 1e-9)


@given(a=st.floats(-100, 100), b=st.floats(-100, 100))
def test_encoder_counts_are_monotone(a: float, b: float) -> None:
    p = EncoderParams()
    lo, hi = min(a, b), max(a, b)
    assert encoder_counts(lo, p) <= encoder_counts(hi, p)


@pytest.mark.parametrize("cpr", [0, -5, 1.5, True])
def test_encoder_params_refuse_bad_counts(cpr: object) -> None:
    with pytest.raises(ConfigError, match=r"^counts_per_rev: "):
        EncoderParams(counts_per_rev=cpr)  # type: ignore[arg-type]


def test_gyro_noise_matches_the_datasheet_density() -> None:
    g = GyroParams(rate=200.0)
    # 0.005 deg/s/sqrt(Hz) over a 100 Hz bandwidth: 0.05 deg/s rms.
    assert g.sigma == pytest.approx(0.05 * DEG)
    noise = NoiseStream(np.random.default_rng(1), block=1000)
    draws = np.array([noise.next() for _ in range(20_000)])
    assert float(np.std(draws)) == pytest.approx(1.0, rel=0.03)
    assert abs(float(np.mean(draws))) < 0.03


@given(
    v=st.floats(-10, 10, allow_nan=False),
    res=st.floats(1e-5, 0.1),
    fs=st.floats(0.5, 5.0),
)
def test_quantize_rounds_to_a_step_and_saturates(v: float, res: float, fs: float) -> None:
    q = quantize(v, res, fs)
    assert abs(q) <= fs + res / 2 + 1e-12
    assert q / res == pytest.approx(round(q / res), abs=1e-6)
    if abs(v) <= fs:
        assert abs(q - v) <= res / 2 + 1e-12


def test_noise_stream_is_reproducible() -> None:
    a = NoiseStream(np.random.default_rng(7), block=3)
    b = NoiseStream(np.random.default_rng(7), block=3)
    assert [a.next() for _ in range(10)] == [b.next() for _ in range(10)]
    assert math.isfinite(a.next())
