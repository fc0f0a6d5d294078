"""Body-frame rates recovered from sampled poses: analytic circular motion and the unicycle."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ringnav.io.kinematics import STANDARD_GRAVITY, body_twist, specific_force


def circle_track(radius: float, omega: float, phase: float, n: int = 2001, dt: float = 1e-3):
    """A body moving on a circle at constant speed, heading tangent (ccw for omega > 0)."""
    t = np.arange(n) * dt
    a = phase + omega * t
    x, y = radius * np.cos(a), radius * np.sin(a)
    theta = a + np.pi / 2
    return t, x, y, theta


@settings(max_examples=40, deadline=None)
@given(
    radius=st.floats(0.2, 5.0),
    omega=st.floats(-3.0, 3.0).filter(lambda w: abs(w) > 0.05),
    phase=st.floats(-np.pi, np.pi),
)
def test_circle_twist_and_centripetal_force(radius: float, omega: float, phase: float) -> None:
    t, x, y, theta = circle_track(radius, omega, phase)
    vx, vy, wz = body_twist(t, x, y, theta)
    dtheta = omega * 1e-3
    # the chord over one sample is shorter than the arc by sinc(dtheta/2)
    chord = radius * omega * np.sinc(dtheta / 2 / np.pi)
    np.testing.assert_allclose(vx, chord, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(vy, 0.0, atol=1e-9)
    np.testing.assert_allclose(wz, omega, rtol=1e-9)
    ax, ay, az = specific_force(t, vx, vy, wz, stride=10)
    np.testing.assert_allclose(ax, 0.0, atol=1e-6)
    np.testing.assert_allclose(ay, radius * omega**2, rtol=1e-5)
    np.testing.assert_allclose(az, STANDARD_GRAVITY)


def test_straight_line_acceleration() -> None:
    """Constant acceleration along a heading: a_x = a, a_y = 0."""
    dt, a, heading = 1e-3, 0.7, 0.4
    t = np.arange(1001) * dt
    s = 0.5 * a * t**2
    x, y = s * np.cos(heading), s * np.sin(heading)
    vx, vy, wz = body_twist(t, x, y, np.full_like(t, heading))
    np.testing.assert_allclose(vx[:-1], a * (t[:-1] + dt / 2), atol=1e-9)
    ax, ay, _ = specific_force(t, vx, vy, wz, stride=5)
    np.testing.assert_allclose(ax, a, rtol=1e-6)
    np.testing.assert_allclose(ay, 0.0, atol=1e-9)


def test_needs_a_single_run() -> None:
    with pytest.raises(ValueError, match="single run"):
        body_twist(np.zeros((2, 5)), np.zeros((2, 5)), np.zeros((2, 5)), np.zeros((2, 5)))
    with pytest.raises(ValueError, match="stride"):
        specific_force(np.arange(3.0), np.zeros(3), np.zeros(3), np.zeros(3), stride=0)


def test_period_mean_is_the_window_mean() -> None:
    from ringnav.io.kinematics import period_mean

    rng = np.random.default_rng(3)
    a = rng.normal(size=57)
    for stride in (1, 2, 10, 57, 100):
        expected = [np.mean(a[k : k + stride]) for k in range(a.size)]
        np.testing.assert_allclose(period_mean(a, stride), expected, rtol=1e-12, atol=1e-14)
    # a sign flipping every sample averages to its mean, whatever the phase
    flip = np.where(np.arange(100) % 2 == 0, 4.5, -0.5)
    np.testing.assert_allclose(period_mean(flip, 10)[:91], 2.0)
    # NaN samples (no reading) are left out; a window of NaN stays NaN
    b = np.array([1.0, np.nan, 3.0, np.nan, np.nan, np.nan])
    np.testing.assert_array_equal(period_mean(b, 2), [1.0, 3.0, 3.0, np.nan, np.nan, np.nan])
    with pytest.raises(ValueError, match="stride"):
        period_mean(b, 0)
