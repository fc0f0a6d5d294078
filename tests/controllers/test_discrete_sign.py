"""The discrete-time sign modes of the sliding-mode law, the implicit one in particular."""

from __future__ import annotations

import functools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ringnav.controllers.errors import E1, E2, E3
from ringnav.controllers.law import SlidingModeController
from ringnav.controllers.sliding_mode import SlidingModeGains
from ringnav.dispatch import simulate
from ringnav.references.base import ReferenceSignals
from ringnav.scenarios.build import build_loop, build_sim
from ringnav.scenarios.loader import load_scenario
from ringnav.sim.trajectory import Trajectory

pos = st.floats(1e-2, 20.0)


def _signals(v_r: float, omega_r: float) -> ReferenceSignals:
    z = np.array(0.0)
    return ReferenceSignals(x_r=z, y_r=z, theta_r=z, v_r=np.array(v_r), omega_r=np.array(omega_r))


@settings(max_examples=200)
@given(
    k1=pos,
    ks=pos,
    h=st.floats(1e-4, 0.05),
    e=st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-3, 3)),
    v_r=st.floats(0, 5),
    omega_r=st.floats(-5, 5),
)
def test_implicit_sign_solves_the_backward_euler_inclusion(
    k1: float, ks: float, h: float, e: tuple[float, float, float], v_r: float, omega_r: float
) -> None:
    """e1+ = e1 + h (e2 w - k1 e1+ - ks s), s in Sign(e1+); e1+ = 0 iff |e1 + h e2 w| <= h ks."""
    ctrl = SlidingModeController(
        gains=SlidingModeGains(k1=k1, k2=2.0, k3=12.5, ks=ks), sign="implicit"
    )
    ee = np.array(e)
    u = ctrl(np.zeros(3), ee, _signals(v_r, omega_r), h)
    v, omega = float(u[0]), float(u[1])
    s, e1_next = (float(x) for x in ctrl.sign_value(ee, np.array(omega), h))
    pred = ee[E1] + h * ee[E2] * omega
    assert -1.0 <= s <= 1.0
    assert e1_next == pytest.approx(
        ee[E1] + h * (ee[E2] * omega - k1 * e1_next - ks * s), abs=1e-12
    )
    if abs(pred) <= h * ks:
        assert e1_next == 0.0
        assert s == pytest.approx(pred / (h * ks), abs=1e-12)
    else:
        assert s == np.sign(pred)
        assert np.sign(e1_next) == np.sign(pred)
    # Forward Euler of (23) under the applied v lands exactly on e1+ (0 inside the band).
    euler = ee[E1] + h * (ee[E2] * omega + v_r * np.cos(ee[E3]) - v)
    assert euler == pytest.approx(e1_next, abs=1e-12 * (1 + abs(v) + abs(pred) / h))


@functools.cache
def run(name: str, sign: str, h: float) -> tuple[Trajectory, np.ndarray]:
    sc = load_scenario(name, [f"controller.sign={sign}", f"sim.dt={h}", "sim.t_final=8"])
    loop = build_loop(sc)
    traj = simulate(loop, build_sim(sc))
    e = np.stack((traj.e1, traj.e2, traj.e3), axis=-1)
    s, _ = loop.controller.sign_value(e, traj.omega, h)  # type: ignore[attr-defined]
    return traj, np.asarray(s)


STEADY = 4.0  # s; the reaching phase is over well before


@pytest.mark.parametrize("name", ["fig2", "fig3"])
def test_implicit_sign_does_not_switch_in_steady_state(name: str) -> None:
    for h in (0.01, 0.005):
        traj, s = run(name, "implicit", h)
        ss = traj.t >= STEADY
        assert np.max(np.abs(s[ss])) < 1.0  # inside the band: never saturated at +-1
        assert np.max(np.abs(np.diff(s[ss]))) < 0.01  # continuous, no +-1 flips
        explicit, s_exp = run(name, "explicit", h)
        flips = np.sum(np.abs(np.diff(s_exp[explicit.t >= STEADY])) == 2.0)
        assert flips > 0.3 * ss.sum()  # the explicit law flips at a good part of the samples


@pytest.mark.parametrize("h", [0.01, 0.005])
def test_implicit_e1_band_is_h_times_max_d1(h: float) -> None:
    traj, _ = run("fig3", "implicit", h)
    ss = traj.t >= STEADY
    max_d1 = 0.25
    assert np.max(np.abs(traj.e1[ss])) <= h * max_d1
    explicit, _ = run("fig3", "explicit", h)
    assert np.max(np.abs(explicit.e1[ss])) > 5 * np.max(np.abs(traj.e1[ss]))


def test_implicit_lands_e1_on_zero_without_disturbance() -> None:
    """Disturbance-free, the sampled band is only the O(h^2) inter-sample drift, far below h ks."""
    for h in (0.01, 0.005):
        traj, _ = run("fig2", "implicit", h)
        band = np.max(np.abs(traj.e1[traj.t >= STEADY]))
        assert band < 1e-3 * h * 2.5
