"""The spacing law's claim (docs/FLEET.md), checked numerically, and the single model source.

On the cycle and unsaturated, the gap errors obey de/dt = -(K/d) L e: they decay
at the rate of :func:`predicted_rate` (ring neighbours: K (1 - cos(2 pi/N));
all-to-all: K N/(N-1), every mode alike).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from ringnav.controllers.law import SlidingModeController
from ringnav.controllers.sliding_mode import SlidingModeGains
from ringnav.dispatch import simulate
from ringnav.fleet import Fleet, SafetyFilter, simulate_fleet
from ringnav.fleet.metrics import fleet_metrics, gap_errors
from ringnav.fleet.phase import consensus, predicted_rate
from ringnav.fleet.phase import gap_errors as slot_gap_errors
from ringnav.references.governor import GovernedVanDerPol
from ringnav.references.ring import Ring
from ringnav.references.vdp import VanDerPol
from ringnav.sim.loop import ClosedLoop, SimConfig

RING = Ring(cx=0.0, cy=0.0, rho=2.0, direction="cw")
OSC = VanDerPol(mu=0.5, eps=0.8, ring=RING)
LAW = SlidingModeController(gains=SlidingModeGains(k1=0.8, k2=2.0, k3=4.0, ks=0.3), sign="implicit")


def _on_cycle(phases: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Robots and references on the cycle at ring phases ``phases`` (cw: polar angle -psi)."""
    a = -phases
    x, y = RING.rho * np.cos(a), RING.rho * np.sin(a)
    return np.stack((x, y, a - np.pi / 2), axis=-1), np.stack((x, y), axis=-1)


@pytest.mark.parametrize("coupling", ["neighbours", "all"])
def test_gap_errors_decay_at_the_predicted_rate(coupling: str) -> None:
    n, gain = 6, 0.2
    k = np.arange(n)
    # Splay plus a small first Fourier mode: unsaturated, one mode for the ring graph.
    phases = -2 * np.pi * k / n + 0.05 * np.cos(2 * np.pi * k / n)
    q0, s0 = _on_cycle(phases)
    fleet = Fleet(oscillator=OSC, controller=LAW, coupling=coupling, gain=gain, max_scale=0.5)  # type: ignore[arg-type]
    traj = simulate_fleet(fleet, q0, s0, SimConfig(t_final=15.0, dt=0.01, max_step=0.01))
    err = np.linalg.norm(gap_errors(traj, RING, reference=True), axis=0)
    t = traj.t
    window = (t > 1.0) & (err > 1e-9)
    measured = -np.polyfit(t[window], np.log(err[window]), 1)[0]
    predicted = predicted_rate(n, coupling, gain)  # type: ignore[arg-type]
    assert measured == pytest.approx(predicted, rel=0.01)
    # all-to-all is faster than ring neighbours: 2.4 x for N = 6, about 50 x for N = 50
    assert predicted_rate(n, "all", gain) > 2 * predicted_rate(n, "neighbours", gain)
    assert predicted_rate(50, "all", gain) > 50 * predicted_rate(50, "neighbours", gain)
    # the coordination stayed in its unsaturated band and the mean rate is mu
    assert np.max(np.abs(traj.signals["lambda"] - 1.0)) < 0.5
    assert np.mean(traj.signals["lambda"][:, -1]) == pytest.approx(1.0, abs=1e-9)


def test_consensus_is_the_laplacian_of_the_gap_errors() -> None:
    rng = np.random.default_rng(1)
    theta = rng.normal(size=7)
    e = slot_gap_errors(theta)
    # neighbours: u_k = (K/2) (e_k - e_{k+1}); its sum is zero, so the mean rate stays mu.
    u = consensus(theta, "neighbours", 0.4)
    assert np.allclose(u, 0.2 * (e - np.roll(e, -1)))
    assert abs(np.sum(u)) < 1e-12
    assert abs(np.sum(consensus(theta, "all", 0.4))) < 1e-12
    assert np.all(consensus(np.full(5, 3.0), "all", 1.0) == 0.0)


@pytest.mark.parametrize("coupling", ["neighbours", "all"])
def test_robots_starting_in_the_same_phase_spread_out(coupling: str) -> None:
    # Five robots on one ray (phase 0), at 1.0 ... 4.0 m: every gap starts at 0 but one at 2 pi.
    radii = np.array([1.0, 1.75, 2.5, 3.25, 4.0])
    q0 = np.stack((radii, np.zeros(5), np.full(5, -np.pi / 2)), axis=-1)
    fleet = Fleet(
        oscillator=OSC, controller=LAW, v_max=1.5, omega_max=1.0, coupling=coupling,  # type: ignore[arg-type]
        gain=0.5, max_scale=0.3, radius=0.15, v_limit=2.0, omega_limit=3.0,
        safety=SafetyFilter(safe_distance=0.5, lookahead=0.05, rate=2.0, v_limit=2.0,
                            omega_limit=3.0),
    )  # fmt: skip
    traj = simulate_fleet(fleet, q0, q0[:, :2], SimConfig(t_final=60.0, dt=0.02, max_step=0.02))
    m = fleet_metrics(traj, ring=RING, mu=OSC.mu)
    assert m["collisions"] == 0
    assert m["min_distance"] >= 2 * fleet.radius
    assert m["final_max_gap_error_deg"] < 2.0
    assert m["time_to_spacing"] < 60.0


def test_one_robot_is_the_single_robot_engine_bit_for_bit() -> None:
    ref = GovernedVanDerPol(oscillator=OSC, v_max=1.5, omega_max=1.0)
    q0, s0 = np.array([[-3.1, 0.27, np.pi / 4]]), np.array([[-3.0, 0.25]])
    cfg = SimConfig(t_final=3.0, dt=0.01, max_step=0.005)
    single = simulate(ClosedLoop(reference=ref, controller=LAW, q0=q0, s0=s0), cfg, engine="numpy")
    fleet = Fleet(oscillator=OSC, controller=LAW, v_max=1.5, omega_max=1.0, gain=0.5,
                  max_scale=0.3)  # fmt: skip
    ft = simulate_fleet(fleet, q0, s0, cfg)
    for name in ("x", "y", "theta", "x_r", "y_r", "theta_r", "v_r", "omega_r", "e1", "v", "omega"):
        assert np.array_equal(ft.signals[name], single.signals[name]), name


def test_an_inactive_filter_leaves_the_papers_law_bit_for_bit() -> None:
    # Four robots far apart, no coordination: each is the single-robot loop (a batch of four).
    q0 = np.array([[6.0, 0.0, 1.0], [0.0, 6.0, 2.0], [-6.0, 0.0, 3.0], [0.0, -6.0, -1.0]])
    cfg = SimConfig(t_final=2.0, dt=0.01, max_step=0.01)
    ref = GovernedVanDerPol(oscillator=OSC, v_max=1.5, omega_max=1.0)
    batch = simulate(ClosedLoop(reference=ref, controller=LAW, q0=q0, s0=q0[:, :2]), cfg,
                     engine="numpy")  # fmt: skip
    guard = SafetyFilter(safe_distance=0.5, lookahead=0.05, rate=2.0)
    fleet = Fleet(oscillator=OSC, controller=LAW, v_max=1.5, omega_max=1.0, safety=guard)
    ft = simulate_fleet(fleet, q0, q0[:, :2], cfg)
    assert not np.any(ft.signals["filtered"])
    for name in ("x", "y", "theta", "v", "omega", "v_r", "omega_r"):
        assert np.array_equal(ft.signals[name], batch.signals[name]), name
    # ... and the same robots made to meet are filtered: the filter is not a no-op.
    close = dataclasses.replace(guard, safe_distance=20.0)
    ft2 = simulate_fleet(dataclasses.replace(fleet, safety=close), q0, q0[:, :2], cfg)
    assert np.any(ft2.signals["filtered"])
