import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from ringnav.core.errors import ConfigError
from ringnav.references import Ring, VanDerPol


def _flow(ref: VanDerPol, start: tuple[float, float], t_end: float) -> np.ndarray:
    sol = solve_ivp(lambda t, z: ref.rhs(t, z), (0, t_end), start, rtol=1e-10, atol=1e-12)
    return sol.y[:, -1]


@pytest.mark.parametrize("direction", ["cw", "ccw"])
@pytest.mark.parametrize("start", [(0.3, 0.1), (-3.0, 0.25), (1.0, -5.0), (-0.01, 0.0)])
def test_theorem1_converges_to_radius_rho(direction: str, start: tuple[float, float]) -> None:
    ref = VanDerPol(mu=1.0, eps=0.8, ring=Ring(cx=0.5, cy=-0.25, rho=2.0, direction=direction))
    z0 = (start[0] + ref.ring.cx, start[1] + ref.ring.cy)
    end = _flow(ref, z0, 60.0)
    assert np.hypot(end[0] - ref.ring.cx, end[1] - ref.ring.cy) == pytest.approx(2.0, abs=1e-6)


@pytest.mark.parametrize("direction", ["cw", "ccw"])
def test_centre_is_an_equilibrium_and_refused_as_start(direction: str) -> None:
    ref = VanDerPol(mu=1.0, eps=0.8, ring=Ring(cx=1.0, cy=2.0, rho=2.0, direction=direction))
    assert np.all(ref.rhs(0.0, np.array([1.0, 2.0])) == 0.0)
    with pytest.raises(ConfigError, match=r"^x0: .*unstable equilibrium"):
        ref.initial_state(1.0, 2.0)


@pytest.mark.parametrize(("direction", "sign"), [("cw", -1.0), ("ccw", 1.0)])
def test_direction_of_circulation(direction: str, sign: float) -> None:
    # NOTES item 3: (14)-(15) turn clockwise, the polar angle changes at -mu.
    ref = VanDerPol(mu=1.7, eps=0.8, ring=Ring(rho=2.0, direction=direction))
    for angle in np.linspace(0, 2 * np.pi, 7):
        p = 2.0 * np.array([np.cos(angle), np.sin(angle)])
        f = ref.rhs(0.0, p)
        polar_rate = (p[0] * f[1] - p[1] * f[0]) / 4.0
        assert polar_rate == pytest.approx(sign * 1.7)


def test_paper_reversal_is_repelling_and_mirror_is_attracting() -> None:
    # NOTES item 4: -f from (-3, 0.25) escapes; the mirrored ccw oscillator converges.
    ref = VanDerPol(mu=1.0, eps=0.8, ring=Ring(rho=2.0))
    sol = solve_ivp(lambda t, z: -ref.rhs(t, z), (0, 0.6), [-3.0, 0.25], rtol=1e-9)
    assert np.hypot(*sol.y[:, -1]) > 50.0
    ccw = VanDerPol(mu=1.0, eps=0.8, ring=Ring(rho=2.0, direction="ccw"))
    assert np.hypot(*_flow(ccw, (-3.0, 0.25), 40.0)) == pytest.approx(2.0, abs=1e-6)


params = st.tuples(
    st.floats(0.2, 3.0),  # mu
    st.floats(0.05, 3.0),  # eps
    st.floats(0.2, 5.0),  # rho
    st.sampled_from(["cw", "ccw"]),
    st.floats(-3.0, 3.0),
    st.floats(-3.0, 3.0),
)


@settings(max_examples=200, deadline=None)
@given(params)
def test_closed_form_turn_rate_matches_derivative_of_heading(p: tuple) -> None:
    mu, eps, rho, direction, a, b = p
    ref = VanDerPol(mu=mu, eps=eps, ring=Ring(rho=rho, direction=direction))
    z = np.array([a * rho, b * rho])
    v_r = float(ref.speed(z))
    if v_r < 1e-3:
        return
    f = ref.rhs(0.0, z)
    h = 1e-6 / max(1.0, v_r)
    # theta_r along the flow: central difference of the tangent heading.
    dtheta = np.angle(np.exp(1j * (ref.heading(z + h * f) - ref.heading(z - h * f)))) / (2 * h)
    omega_r = float(ref.turn_rate(z))
    assert omega_r == pytest.approx(float(dtheta), rel=1e-5, abs=1e-5)
    assert v_r == pytest.approx(float(np.hypot(*f)), rel=1e-14)


def test_signals_heading_is_tangent_from_atan2() -> None:
    # NOTES items 1-2: theta_r(0) at (-3, 0.25) is about 1.446 rad, not pi/4.
    ref = VanDerPol(mu=1.0, eps=0.8, ring=Ring(rho=2.0))
    sig = ref.signals(0.0, np.array([-3.0, 0.25]))
    assert float(sig.theta_r) == pytest.approx(1.4457, abs=1e-3)


@pytest.mark.parametrize(
    ("field", "kwargs", "ring_kwargs"),
    [
        ("mu", {"mu": 0.0}, {}),
        ("eps", {"eps": -1.0}, {}),
        ("rho", {}, {"rho": float("nan")}),
        ("cx", {}, {"cx": float("inf")}),
        ("cy", {}, {"cy": "0"}),
        ("direction", {}, {"direction": "up"}),
    ],
)
def test_validation_names_the_field(field: str, kwargs: dict, ring_kwargs: dict) -> None:
    base = {"mu": 1.0, "eps": 0.8}
    with pytest.raises(ConfigError) as info:
        VanDerPol(**{**base, **kwargs}, ring=Ring(**{"rho": 2.0, **ring_kwargs}))
    assert info.value.field == field


def test_ring_is_required_and_typed() -> None:
    with pytest.raises(ConfigError) as info:
        VanDerPol(mu=1.0, eps=0.8, ring=2.0)  # type: ignore[arg-type]
    assert info.value.field == "ring"


def test_ring_helpers() -> None:
    ring = Ring(cx=1.0, cy=-2.0, rho=2.0, direction="ccw")
    assert ring.sign == -1.0
    assert not ring.clockwise
    assert Ring(rho=1.0).sign == 1.0
    assert float(ring.radius_error(4.0, 2.0)) == pytest.approx(3.0)
    assert float(ring.polar_angle(1.0, 0.0)) == pytest.approx(np.pi / 2)
    assert ring.nearest_phase(1.0, -2.0) == 0.0
    assert ring.with_radius(3.0) == Ring(cx=1.0, cy=-2.0, rho=3.0, direction="ccw")
    np.testing.assert_array_equal(
        ring.radius_error(np.array([1.0, 3.0]), np.array([0.0, -2.0])), [0.0, 0.0]
    )


def test_batch_equals_loop() -> None:
    ref = VanDerPol(mu=1.0, eps=0.8, ring=Ring(rho=2.0, direction="ccw"))
    z = np.random.default_rng(1).normal(size=(4, 3, 2))
    batched = ref.turn_rate(z)
    for idx in np.ndindex(4, 3):
        # equal up to rounding: numpy's vector loops may fuse operations differently
        np.testing.assert_allclose(batched[idx], ref.turn_rate(z[idx]), rtol=1e-14, atol=1e-15)
