"""The implicit law with a drift observer: O(h^2) e1 band, validation, batch = loop."""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
import pytest

from ringnav.controllers.law import SlidingModeController
from ringnav.controllers.observer import ImplicitWithObserver
from ringnav.controllers.sliding_mode import SlidingModeGains
from ringnav.core.errors import ConfigError
from ringnav.dispatch import simulate
from ringnav.references.base import ReferenceSignals
from ringnav.scenarios.build import build_loop, build_sim
from ringnav.scenarios.loader import load_scenario
from ringnav.sim.filippov import simulate_filippov
from ringnav.sim.trajectory import Trajectory

GAINS = SlidingModeGains(k1=0.8, k2=2.0, k3=12.5, ks=2.5)


@functools.cache
def run(h: float, gain: float) -> Trajectory:
    sc = load_scenario(
        "fig3",
        [
            f"sim.dt={h}",
            "controller.sign=implicit",
            f"controller.observer_gain={gain}",
            "sim.t_final=8",
        ],
    )
    return simulate(build_loop(sc), build_sim(sc))


def band(traj: Trajectory) -> float:
    return float(np.max(np.abs(traj.e1[traj.t >= 4.0])))


@pytest.mark.parametrize("gain", [1.0, 0.5])
def test_observer_makes_the_e1_band_second_order(gain: float) -> None:
    b10, b5 = band(run(0.01, gain)), band(run(0.005, gain))
    assert 3.0 < b10 / b5 < 5.0  # O(h^2)
    # max |d d1/dt| = 0.25 * 0.5: the drift changes by at most that times h per period.
    assert b10 <= 0.125 * 0.01**2 / gain * 1.1
    assert b10 < band(run(0.01, 0.0)) / 50


def test_observer_keeps_the_sign_term_continuous() -> None:
    traj = run(0.01, 1.0)
    tail = traj.t >= 4.0
    assert np.max(np.abs(np.diff(traj.v[tail]))) < 0.01


def test_zero_gain_is_the_plain_implicit_law() -> None:
    plain = run(0.01, 0.0)
    sc = load_scenario("fig3", ["sim.dt=0.01", "controller.sign=implicit", "sim.t_final=8"])
    assert isinstance(build_loop(sc).controller, SlidingModeController)
    np.testing.assert_array_equal(plain.v, simulate(build_loop(sc), build_sim(sc)).v)


def test_first_step_is_the_implicit_law() -> None:
    e = np.array([0.01, -0.02, 0.1])
    ref = ReferenceSignals(
        x_r=np.array(0.0),
        y_r=np.array(0.0),
        theta_r=np.array(0.0),
        v_r=np.array(2.0),
        omega_r=np.array(-1.0),
    )
    obs = ImplicitWithObserver(gains=GAINS, observer_gain=1.0)
    imp = SlidingModeController(gains=GAINS, sign="implicit")
    u_obs, state = obs.step(np.zeros(3), e, ref, 0.01, obs.init(()))
    u_imp, none = imp.step(np.zeros(3), e, ref, 0.01, imp.init(()))
    np.testing.assert_allclose(u_obs, u_imp)
    assert none is None
    # The state carries the prediction into the next sample: the second step differs.
    u2, _ = obs.step(np.zeros(3), e, ref, 0.01, state)
    assert not np.allclose(u2, u_imp)


def test_batch_equals_loop() -> None:
    sc = load_scenario(
        "fig3",
        ["sim.dt=0.01", "controller.sign=implicit", "controller.observer_gain=1", "sim.t_final=1"],
    )
    loop, config = build_loop(sc), build_sim(sc)
    q0s = np.stack([loop.q0, loop.q0 + np.array([0.05, -0.03, 0.1])])
    batch = simulate(dataclasses.replace(loop, q0=q0s, s0=np.stack([loop.s0] * 2)), config)
    for i in range(2):
        one = simulate(dataclasses.replace(loop, q0=q0s[i]), config)
        np.testing.assert_allclose(batch.member(i).e1, one.e1, rtol=0, atol=1e-14)


@pytest.mark.parametrize("gain", [-0.1, 2.0, float("nan")])
def test_observer_gain_is_validated(gain: float) -> None:
    with pytest.raises(ConfigError, match=r"^observer_gain: "):
        ImplicitWithObserver(gains=GAINS, observer_gain=gain)


def test_observer_needs_the_implicit_sign_and_the_sampled_engine() -> None:
    with pytest.raises(ConfigError, match="implicit"):
        build_loop(load_scenario("fig3", ["controller.observer_gain=1"]))
    sc = load_scenario(
        "fig3", ["controller.sign=implicit", "controller.observer_gain=1", "sim.method=filippov"]
    )
    with pytest.raises(ConfigError, match=r"sim\.method"):
        simulate_filippov(build_loop(sc), build_sim(sc))
