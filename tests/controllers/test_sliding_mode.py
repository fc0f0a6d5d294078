import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ringnav.controllers import (
    InputLimits,
    SlidingModeController,
    SlidingModeGains,
    body_frame_errors,
    lyapunov,
    lyapunov_rate,
    residual_set_excess,
)
from ringnav.core.errors import ConfigError
from ringnav.references import ReferenceSignals

GAINS = SlidingModeGains(k1=0.8, k2=2.0, k3=12.5, ks=2.5)
finite = st.floats(-10.0, 10.0)


@given(finite, finite, finite, finite, finite, finite)
def test_errors_are_the_rotated_difference(x, y, th, xr, yr, thr) -> None:
    e = body_frame_errors(np.array([x, y, th]), np.array(xr), np.array(yr), np.array(thr))
    assert float(np.hypot(e[0], e[1])) == pytest.approx(float(np.hypot(xr - x, yr - y)), abs=1e-9)
    assert -np.pi < e[2] <= np.pi
    assert np.sin(e[2]) == pytest.approx(np.sin(thr - th), abs=1e-9)
    # e1 is the component along the robot's heading
    assert e[0] == pytest.approx((xr - x) * np.cos(th) + (yr - y) * np.sin(th), abs=1e-9)


@settings(max_examples=200)
@given(finite, finite, st.floats(-3.1, 3.1), st.floats(0.0, 5.0), finite, finite, finite, finite)
def test_lyapunov_rate_is_32_along_the_plant(e1, e2, e3, v_r, omega_r, d1, d2, wild) -> None:
    # dV/dt = grad V . de/dt with the law (26)-(27) must equal (32) (with d -> -d: the
    # error dynamics of the plant (1)-(3), see the erratum in lyapunov_rate), whatever omega_r.
    e = np.array([e1, e2, e3])
    ref = ReferenceSignals(
        x_r=np.array(0.0),
        y_r=np.array(0.0),
        theta_r=np.array(0.0),
        v_r=np.array(v_r),
        omega_r=np.array(omega_r + 0.0 * wild),
    )
    ctrl = SlidingModeController(gains=GAINS)
    v, w = ctrl(np.zeros(3), e, ref, 1e-3)
    de1 = e2 * (w + d2) + v_r * np.cos(e3) - v - d1
    de2 = -e1 * (w + d2) + v_r * np.sin(e3)
    de3 = omega_r - w - d2
    dV = e1 * de1 + e2 * de2 + np.sin(e3) * de3 / GAINS.k2
    expected = float(lyapunov_rate(e, np.array([d1, d2]), GAINS))
    assert float(dV) == pytest.approx(expected, rel=1e-9, abs=1e-9)


def test_lyapunov_is_31() -> None:
    e = np.array([0.3, -0.4, 0.5])
    assert float(lyapunov(e, GAINS)) == pytest.approx(0.125 + (1 - np.cos(0.5)) / 2.0)


def test_residual_set_contains_origin_only_for_zero_bound() -> None:
    assert float(residual_set_excess(np.zeros(3), GAINS, 0.0)) == 0.0
    assert float(residual_set_excess(np.array([1e-3, 0, 0]), GAINS, 0.0)) > 0
    assert float(residual_set_excess(np.array([1e-4, 0, 0]), GAINS, 0.25)) < 0


@pytest.mark.parametrize("name", ["k1", "k2", "k3", "ks"])
@pytest.mark.parametrize("value", [0.0, -1.0, float("inf")])
def test_gains_must_be_positive(name: str, value: float) -> None:
    kw = {"k1": 1.0, "k2": 1.0, "k3": 1.0, "ks": 1.0, name: value}
    with pytest.raises(ConfigError) as info:
        SlidingModeGains(**kw)
    assert info.value.field == name  # the model names its own field; the loader adds controller.


def test_saturation_needs_phi() -> None:
    with pytest.raises(ConfigError, match=r"^phi: must be set .* when sign = 'saturation'"):
        SlidingModeController(gains=GAINS, sign="saturation")
    with pytest.raises(ConfigError, match=r"^sign: "):
        SlidingModeController(gains=GAINS, sign="smooth")  # type: ignore[arg-type]


def test_input_limits_keep_curvature_when_wheels_saturate() -> None:
    lim = InputLimits(max_v=1.0, max_omega=5.0, max_wheel_speed=10.0)
    u = lim.apply(np.array([[0.9, 4.0], [3.0, 0.0]]))
    # first: wheel speed (0.9 + 4*0.1)/0.066 = 19.7 > 10 -> scaled, ratio kept
    assert u[0, 1] / u[0, 0] == pytest.approx(4.0 / 0.9)
    assert (abs(u[0, 0]) + abs(u[0, 1]) * 0.1) / 0.066 == pytest.approx(10.0)
    assert u[1, 0] == pytest.approx(10.0 * 0.066)


def test_error_dynamics_of_the_plant_against_a_numerical_derivative() -> None:
    # Differentiate (22) along (1)-(3) numerically: the disturbance signs of the erratum.
    from ringnav.plants import unicycle_rhs

    rng = np.random.default_rng(3)
    for _ in range(20):
        q = rng.normal(size=3)
        qr = rng.normal(size=3)
        u = rng.normal(size=2)
        d = rng.normal(size=2)
        v_r, omega_r = 1.3, -0.7
        dqr = np.array([v_r * np.cos(qr[2]), v_r * np.sin(qr[2]), omega_r])
        dq = unicycle_rhs(q, u, d)
        h = 1e-7

        def err(s: float, q=q, dq=dq, qr=qr, dqr=dqr) -> np.ndarray:
            qq, rr = q + s * dq, qr + s * dqr
            return body_frame_errors(qq, np.array(rr[0]), np.array(rr[1]), np.array(rr[2]))

        num = (err(h) - err(-h)) / (2 * h)
        e1, e2, e3 = err(0.0)
        w = u[1] + d[1]
        expected = [
            e2 * w + v_r * np.cos(e3) - u[0] - d[0],
            -e1 * w + v_r * np.sin(e3),
            omega_r - u[1] - d[1],
        ]
        np.testing.assert_allclose(num, expected, atol=1e-6)
