"""The switching surface e1 = 0: trigger rule, chart/lift, and the exact e1 dynamics."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ringnav.controllers.errors import E1, E2
from ringnav.core.errors import ConfigError
from ringnav.scenarios.build import build_loop
from ringnav.scenarios.loader import load_scenario
from ringnav.sim.filippov import continuous_rhs
from ringnav.sim.surface import SlidingSurface, WitnessFunction

LOOP = build_loop(load_scenario("fig3"))
SURFACE = SlidingSurface(
    reference=LOOP.reference, gains=LOOP.controller.gains, disturbance=LOOP.disturbance
)

finite = st.floats(-1e3, 1e3, allow_nan=False)


@given(w0=finite, w1=finite)
def test_trigger_rule_is_drakes(w0: float, w1: float) -> None:
    down = WitnessFunction(
        name="w", function=lambda t, z: 0.0, direction="positive_then_non_positive"
    )
    up = WitnessFunction(
        name="w", function=lambda t, z: 0.0, direction="negative_then_non_negative"
    )
    both = WitnessFunction(name="w", function=lambda t, z: 0.0, direction="crosses_zero")
    assert down.triggered(w0, w1) == (w0 > 0 and w1 <= 0)
    assert up.triggered(w0, w1) == (w0 < 0 and w1 >= 0)
    assert both.triggered(w0, w1) == (down.triggered(w0, w1) or up.triggered(w0, w1))


def test_a_step_starting_on_the_surface_never_fires() -> None:
    w = WitnessFunction(name="w", function=lambda t, z: 0.0, direction="crosses_zero")
    assert not w.triggered(0.0, -1.0)
    assert not w.triggered(0.0, 1.0)


def test_witness_direction_is_validated() -> None:
    with pytest.raises(ConfigError, match=r"^direction: "):
        WitnessFunction(name="w", function=lambda t, z: 0.0, direction="sideways")  # type: ignore[arg-type]


def test_classify_follows_the_one_sided_fields() -> None:
    ks = SURFACE.gains.ks
    assert SURFACE.classify(ks * 1.01) == "above"
    assert SURFACE.classify(-ks * 1.01) == "below"
    assert SURFACE.classify(0.3 * ks) == "sliding"
    assert SURFACE.classify(-0.99 * ks) == "sliding"


states = st.tuples(
    st.floats(-4, 4), st.floats(-4, 4), st.floats(-np.pi, np.pi), st.floats(-4, 4), st.floats(-4, 4)
).filter(lambda z: np.hypot(z[3], z[4]) > 0.5)


@settings(max_examples=60, deadline=None)
@given(z=states, t=st.floats(0, 20), sigma=st.floats(-1, 1))
def test_e1_rate_is_a_minus_k1_e1_minus_ks_sigma(
    z: tuple[float, ...], t: float, sigma: float
) -> None:
    """de1/dt = a - k1 e1 - ks sigma with a = e2 (omega + d2) - d1, against a numeric derivative."""
    zz = np.array(z)
    rhs = continuous_rhs(LOOP, lambda e: np.full(e.shape[:-1], sigma))
    f = rhs(t, zz)
    h = 1e-6
    rate = (SURFACE.value(t + h, zz + h * f) - SURFACE.value(t - h, zz - h * f)) / (2 * h)
    e, sig = SURFACE.errors(t, zz)
    a, _ = SURFACE.drift(t, e, sig)
    g = SURFACE.gains
    expected = float(a) - g.k1 * e[E1] - g.ks * sigma
    assert rate == pytest.approx(expected, rel=1e-5, abs=1e-5)


@given(z=states, t=st.floats(0, 20))
def test_lift_of_chart_is_the_projection_on_the_surface(z: tuple[float, ...], t: float) -> None:
    zz = np.array(z)
    e, _ = SURFACE.errors(t, zz)
    on = SURFACE.lift(t, SURFACE.chart(t, zz))
    e_on, _ = SURFACE.errors(t, on)
    assert abs(e_on[E1]) <= 1e-12
    assert e_on[E2] == pytest.approx(e[E2], abs=1e-12)
    assert on[2] == zz[2]
    np.testing.assert_array_equal(on[3:], zz[3:])
    # The robot moved along its heading by e1.
    assert np.hypot(on[0] - zz[0], on[1] - zz[1]) == pytest.approx(abs(e[E1]), abs=1e-12)
