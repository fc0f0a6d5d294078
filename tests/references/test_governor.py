"""The speed governor keeps the VdP path and cycle and bounds v_r and omega_r."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from ringnav.controllers.base import InputLimits
from ringnav.controllers.law import SlidingModeController
from ringnav.controllers.sliding_mode import SlidingModeGains
from ringnav.core.errors import ConfigError
from ringnav.dispatch import simulate
from ringnav.references.governor import GovernedVanDerPol
from ringnav.references.ring import Ring
from ringnav.references.vdp import VanDerPol
from ringnav.sim import ClosedLoop, SimConfig, simulate_reference

VDP = VanDerPol(mu=1.0, eps=0.8, ring=Ring(rho=2.0))
GOV = GovernedVanDerPol(oscillator=VDP, v_max=2.4, omega_max=3.0)
GAINS = SlidingModeGains(k1=0.8, k2=2.0, k3=12.5, ks=2.5)


@pytest.mark.parametrize("direction", ["cw", "ccw"])
def test_same_path_as_the_oscillator(direction: str) -> None:
    # The governed state at t equals the ungoverned one at tau(t) = int_0^t lambda.
    vdp = VanDerPol(mu=1.0, eps=0.8, ring=Ring(rho=2.0, direction=direction))  # type: ignore[arg-type]
    gov = GovernedVanDerPol(oscillator=vdp, v_max=2.4, omega_max=3.0)
    s0 = np.array([-5.0, 6.0])

    def governed(t: float, z: np.ndarray) -> np.ndarray:
        s = z[:2]
        return np.append(gov.rhs(t, s), gov.time_scale(s))

    g = solve_ivp(governed, (0.0, 15.0), np.append(s0, 0.0), rtol=1e-10, atol=1e-12)
    tau_end = g.y[2, -1]
    u = solve_ivp(vdp.rhs, (0.0, tau_end), s0, rtol=1e-10, atol=1e-12, dense_output=True)
    ungoverned_at_tau = u.sol(g.y[2]).T
    assert np.max(np.abs(ungoverned_at_tau - g.y[:2].T)) < 1e-5
    # The governor really slowed it down: over a second of oscillator time is skipped.
    assert tau_end < 15.0 - 1.0


def test_bounds_and_heading_hold_far_from_the_ring() -> None:
    rng = np.random.default_rng(1)
    s = rng.uniform(-10.0, 10.0, size=(2000, 2))
    sig, raw = GOV.signals(0.0, s), VDP.signals(0.0, s)
    assert np.all(sig.v_r <= 2.4 * (1 + 1e-12))
    assert np.all(np.abs(sig.omega_r) <= 3.0 * (1 + 1e-12))
    np.testing.assert_array_equal(sig.theta_r, raw.theta_r)
    lam = GOV.time_scale(s)
    np.testing.assert_allclose(sig.v_r, lam * raw.v_r)
    np.testing.assert_allclose(sig.omega_r, lam * raw.omega_r)
    # Speed is the norm of the governed field, as (18) requires.
    f = GOV.rhs(0.0, s)
    np.testing.assert_allclose(np.hypot(f[:, 0], f[:, 1]), sig.v_r, rtol=1e-12)
    assert np.all((lam > 0) & (lam <= 1))
    # Off the cycle it does act.
    assert np.mean(lam < 1) > 0.5


def test_heading_rate_is_scaled_turn_rate_along_the_motion() -> None:
    # d theta_r/dt = lambda * omega_r exactly, although lambda varies: check it
    # against a numeric derivative of theta_r along a governed run.
    tr = simulate_reference(GOV, np.array([6.0, -5.0]), SimConfig(t_final=6.0, dt=1e-3))
    dtheta = np.gradient(tr.theta_r, tr.t)
    inner = slice(5, -5)
    # At the few samples where the active bound switches lambda has a kink; compare
    # the bulk of the run.
    err = np.abs(dtheta[inner] - tr.omega_r[inner])
    assert np.quantile(err, 0.99) < 1e-3


def test_cycle_unchanged_and_attracting() -> None:
    # On the cycle the bounds exceed mu*rho and mu: lambda = 1, same period.
    phi = np.linspace(0, 2 * np.pi, 50)
    on = np.stack([2.0 * np.cos(phi), 2.0 * np.sin(phi)], axis=-1)
    np.testing.assert_allclose(GOV.time_scale(on), 1.0)
    # From inside and from far outside the governed reference reaches the cycle.
    s0 = np.array([[0.3, 0.1], [8.0, 1.0], [-5.7, 5.7], [0.0, -8.0]])
    tr = simulate_reference(GOV, s0, SimConfig(t_final=30.0, dt=5e-3, max_step=5e-3))
    r = np.hypot(tr.x_r, tr.y_r)
    # On the ring by the end, and staying there over the last 5 s.
    assert np.all(np.abs(r[:, -1000:] - 2.0) < 1e-3)


def test_far_entry_stays_within_the_limits_and_converges() -> None:
    # A start at 4 rho: with the governor the SMC loop never asks more than the
    # robot can give (no limiter needed) and still reaches the ring; without it,
    # the same start asks far more.
    limits = InputLimits(max_v=3.0, max_omega=6.0)
    q_start = np.array([-5.657, 5.657])
    s0 = GOV.initial_state(*q_start)
    theta0 = float(GOV.signals(0.0, s0).theta_r)
    q0 = np.array([*q_start, theta0])
    ctrl = SlidingModeController(gains=GAINS, sign="implicit")
    cfg = SimConfig(t_final=25.0, dt=4e-3, max_step=4e-3)
    tr = simulate(ClosedLoop(reference=GOV, controller=ctrl, q0=q0, s0=s0), cfg)
    assert tr.ok
    assert np.max(np.abs(tr.v)) <= limits.max_v
    assert np.max(np.abs(tr.omega)) <= limits.max_omega
    assert np.max(tr.v_r) <= 2.4 + 1e-9
    r = np.hypot(tr.x, tr.y)
    assert abs(r[-1] - 2.0) < 0.01 * 2.0
    short = SimConfig(t_final=1.0, dt=4e-3, max_step=4e-3)
    raw = simulate(ClosedLoop(reference=VDP, controller=ctrl, q0=q0, s0=s0), short)
    assert np.max(np.abs(raw.v)) > 10 * limits.max_v


def test_with_no_bound_it_is_the_oscillator() -> None:
    gov = GovernedVanDerPol(oscillator=VDP)
    s = np.array([[5.0, 3.0], [0.5, -0.2]])
    np.testing.assert_array_equal(gov.rhs(0.0, s), VDP.rhs(0.0, s))
    assert gov.state_dim == 2
    assert (gov.ring.rho, gov.ring.cx, gov.ring.cy) == (2.0, 0.0, 0.0)
    assert gov.ring is VDP.ring


@given(st.floats(min_value=-1e3, max_value=0.0))
@settings(max_examples=25, deadline=None)
def test_refuses_non_positive_bounds(bad: float) -> None:
    with pytest.raises(ConfigError, match="v_max"):
        GovernedVanDerPol(oscillator=VDP, v_max=bad)
    with pytest.raises(ConfigError, match="omega_max"):
        GovernedVanDerPol(oscillator=VDP, omega_max=bad)


@given(
    st.floats(min_value=-20, max_value=20),
    st.floats(min_value=-20, max_value=20),
    st.floats(min_value=0.1, max_value=10),
    st.floats(min_value=0.1, max_value=10),
)
@settings(max_examples=100, deadline=None)
def test_scale_in_unit_interval(x: float, y: float, v_max: float, w_max: float) -> None:
    gov = GovernedVanDerPol(oscillator=VDP, v_max=v_max, omega_max=w_max)
    s = np.array([x, y])
    if np.hypot(x, y) < 1e-6:
        return
    lam = float(gov.time_scale(s))
    assert 0.0 < lam <= 1.0
    sig = gov.signals(0.0, s)
    assert float(sig.v_r) <= v_max * (1 + 1e-9)
    assert abs(float(sig.omega_r)) <= w_max * (1 + 1e-9)
