"""diff_drive_controller-style limits and the wheel-speed map."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from ringnav.core.errors import ConfigError
from ringnav.plants.robot import DriveGeometry
from ringnav.runtime.limits import AxisLimits, DiffDriveLimits, body_velocity, wheel_speeds

finite = st.floats(-50, 50, allow_nan=False)


@given(target=finite, prev=st.floats(-1, 1), vmax=st.floats(0.1, 5), amax=st.floats(0.1, 20))
def test_axis_limit_bounds_velocity_and_step(
    target: float, prev: float, vmax: float, amax: float
) -> None:
    lim = AxisLimits(max_velocity=vmax, max_acceleration=amax)
    dt = 0.02
    out = lim.limit(target, prev, dt)
    assert abs(out - prev) <= amax * dt + 1e-12
    if abs(prev) <= vmax:
        assert abs(out) <= vmax + 1e-12
    if abs(target) <= vmax and abs(target - prev) <= amax * dt:
        assert out == target


def test_unlimited_axis_passes_through_and_bad_limits_are_refused() -> None:
    assert AxisLimits().limit(123.0, 0.0, 0.01) == 123.0
    with pytest.raises(ConfigError, match=r"runtime\.linear_x\.max_velocity"):
        AxisLimits(max_velocity=-1.0, name="runtime.linear_x")
    lims = DiffDriveLimits(
        linear_x=AxisLimits(max_velocity=1.0, max_acceleration=2.0),
        angular_z=AxisLimits(max_velocity=4.0, max_acceleration=8.0),
    )
    assert lims.limit(5.0, -9.0, (0.0, 0.0), 0.02) == pytest.approx((0.04, -0.16))


@given(v=finite, w=finite, b=st.floats(0.05, 1.0), r=st.floats(0.01, 0.5))
def test_wheel_speed_map_inverts(v: float, w: float, b: float, r: float) -> None:
    g = DriveGeometry(wheel_separation=b, wheel_radius=r)
    left, right = wheel_speeds(v, w, g)
    assert left == pytest.approx((v - w * b / 2) / r)
    v2, w2 = body_velocity(left, right, g)
    assert v2 == pytest.approx(v, abs=1e-9 * max(1.0, abs(v) + abs(w)))
    assert w2 == pytest.approx(w, abs=1e-9 * max(1.0, abs(w) + abs(v) / b))
    assert math.isfinite(left)
