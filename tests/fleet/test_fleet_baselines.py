"""The fleet baselines do what they claim, on the same loop, starts and limits as ours."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from ringnav.core.errors import ConfigError
from ringnav.fleet.baselines import (
    METHODS,
    BaselineGains,
    DcfController,
    PaleyController,
    baseline_metrics,
    dcf_edges,
    method_setup,
    run_method,
    spacing_errors,
    splay_phases,
)
from ringnav.fleet.metrics import gap_errors
from ringnav.fleet.model import Fleet
from ringnav.fleet.phase import offsets, ring_phase
from ringnav.scenarios.build import build_ring, build_sim
from ringnav.scenarios.build_fleet import build_fleet
from ringnav.scenarios.loader import load_scenario
from ringnav.sim.loop import SimConfig
from ringnav.studies.fleet_baselines import Episode, markdown_table, run_episode, summarize


def _setup(n: int, t_final: float) -> tuple[Fleet, SimConfig]:
    sc = load_scenario("fleet-splay", [f"fleet.n={n}", f"sim.t_final={t_final}"])
    return build_fleet(sc).fleet, build_sim(sc)


def _on_ring(fleet: Fleet, phases: list[float], offset: float = 0.0) -> np.ndarray:
    """Poses at ring phases ``phases`` (radius ``rho + offset``), heading along circulation."""
    r = fleet.ring
    a = -r.sign * np.asarray(phases)
    heading = a - r.sign * math.pi / 2  # the tangent in the direction of circulation
    rad = r.rho + offset
    return np.stack((r.cx + rad * np.cos(a), r.cy + rad * np.sin(a), heading), axis=-1)


def _refs(fleet: Fleet, q0: np.ndarray) -> np.ndarray:
    return np.stack([fleet.oscillator.initial_state(float(x), float(y)) for x, y in q0[:, :2]])


def _sorted_gaps(fleet: Fleet, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    psi = np.sort(np.mod(ring_phase(fleet.ring, x, y), 2 * math.pi))
    return np.diff(np.concatenate((psi, psi[:1] + 2 * math.pi)))


def test_the_tangent_helper_heads_along_circulation() -> None:
    fleet, config = _setup(2, 1.0)
    q0 = _on_ring(fleet, [0.0, math.pi])
    traj = run_method("circle-splay", fleet, q0, _refs(fleet, q0), config, safety=None)
    # on the ring, tangent, and the circle reference right there: the robots barely move off
    r_err = np.abs(np.hypot(traj.signals["x"], traj.signals["y"]) - fleet.ring.rho)
    assert np.max(r_err) < 0.02


def test_paley_law_splays_constant_speed_particles_on_the_ring() -> None:
    # the radius and the phase exchange a lightly damped oscillation: it takes a while
    fleet, config = _setup(4, 200.0)
    q0 = _on_ring(fleet, [0.0, 0.3, 0.5, 2.0], offset=0.3)  # bunched, off the ring
    traj = run_method("paley", fleet, q0, _refs(fleet, q0), config, safety=None)
    sig = traj.signals
    speed = fleet.oscillator.mu * fleet.ring.rho
    assert np.allclose(sig["v"], speed)  # constant speed: it never slows anyone down
    r = np.hypot(sig["x"][:, -1], sig["y"][:, -1])
    assert np.max(np.abs(r - fleet.ring.rho)) < 0.01 * fleet.ring.rho
    gaps = _sorted_gaps(fleet, sig["x"][:, -1], sig["y"][:, -1])
    assert np.max(np.abs(np.degrees(gaps) - 90.0)) < 2.0
    start = _sorted_gaps(fleet, q0[:, 0], q0[:, 1])
    assert np.max(np.abs(np.degrees(start) - 90.0)) > 60.0  # it did the spacing


def test_paley_phase_term_vanishes_at_its_targets_only() -> None:
    fleet, _ = _setup(5, 1.0)
    ring = fleet.ring
    law = PaleyController(ring=ring, speed=1.0, omega0=0.5, kappa=0.5, k_phase=1.0, bound=10.0)
    splay = 0.7 + 2 * math.pi * np.arange(5) / 5
    assert np.allclose(law.phase_term(splay), 0.0, atol=1e-12)
    assert np.allclose(law.phase_term(splay[[0, 2, 4, 1, 3]]), 0.0, atol=1e-12)  # any order
    assert np.max(np.abs(law.phase_term(splay + np.array([0, 0.2, 0, 0, 0])))) > 0.01
    gaps = np.array([math.pi / 2, math.pi / 2, math.pi / 2, math.pi / 4, math.pi / 4])
    shift = ring.sign * offsets(np.roll(gaps, 1))
    shifted = replace(law, shift=shift)
    assert np.allclose(shifted.phase_term(0.3 + shift), 0.0, atol=1e-12)
    assert np.max(np.abs(shifted.phase_term(splay))) > 0.01


def test_paley_law_takes_explicit_gaps_as_shifted_synchrony() -> None:
    fleet, config = _setup(3, 120.0)
    fleet = replace(fleet, gaps=(math.pi / 2, math.pi / 2, math.pi))
    q0 = _on_ring(fleet, [0.0, -0.4, -1.0], offset=0.2)
    traj = run_method("paley", fleet, q0, _refs(fleet, q0), config, safety=None)
    err = np.degrees(np.abs(gap_errors(traj, fleet.ring)[:, -1]))
    assert np.max(err) < 2.0


def test_dcf_converges_to_the_circle_with_the_spacing() -> None:
    fleet, config = _setup(4, 120.0)
    q0 = _on_ring(fleet, [0.0, -0.3, -0.5, -2.0], offset=0.5)
    traj = run_method("dcf", fleet, q0, _refs(fleet, q0), config, safety=None)
    sig = traj.signals
    r = np.hypot(sig["x"][:, -1], sig["y"][:, -1])
    assert np.max(np.abs(r - fleet.ring.rho)) < 0.01 * fleet.ring.rho  # u -> 0 at the target
    assert spacing_errors(traj, fleet.ring)[-1] < 2.0
    assert np.allclose(sig["v"], fleet.oscillator.mu * fleet.ring.rho)  # constant speed


def test_dcf_on_a_closed_ring_graph_holds_the_synchronized_state() -> None:
    # Every edge error the same (2 pi / N) sums to zero at each node of a cycle: the fleet
    # bunched at one phase is an equilibrium of the ring graph, not of the chain (a tree).
    fleet, _ = _setup(5, 1.0)
    n, ring = 5, fleet.ring
    q = _on_ring(fleet, [1.0] * n)
    law = DcfController(
        ring=ring, speed=1.0, k=1.0, u_min=-1.0, u_max=1.0, order=np.arange(n),
        delta=offsets(np.full(n, 2 * math.pi / n)), graph="ring", k_e=1.0, k_n=4.0,
    )  # fmt: skip
    assert np.allclose(law.radius_offsets(q), 0.0, atol=1e-12)
    assert np.max(np.abs(replace(law, graph="chain").radius_offsets(q))) > 0.5
    assert len(dcf_edges(n, "chain")) == n - 1
    assert len(dcf_edges(n, "ring")) == n
    assert len(dcf_edges(n, "all")) == n * (n - 1) // 2


def test_uncoordinated_references_keep_their_gaps_and_ours_closes_them() -> None:
    fleet, config = _setup(4, 30.0)
    q0 = _on_ring(fleet, [0.0, -0.5, -1.0, -4.0])
    s0 = _refs(fleet, q0)
    free = run_method("uncoordinated", fleet, q0, s0, config, safety=None)
    ours = run_method("ours", fleet, q0, s0, config, safety=None)
    e_free = np.degrees(gap_errors(free, fleet.ring))
    e_ours = np.degrees(gap_errors(ours, fleet.ring))
    assert np.allclose(free.signals["lambda"], 1.0)  # no re-timing (governor inactive here)
    assert np.max(np.abs(e_free[:, -1] - e_free[:, 0])) < 1.0  # the gaps do not move
    assert np.max(np.abs(e_free[:, -1])) > 40.0
    assert np.max(np.abs(e_ours[:, -1])) < 0.5 * np.max(np.abs(e_ours[:, 0]))


def test_circle_splay_assigns_the_pattern_nearest_the_starts() -> None:
    fleet, config = _setup(4, 20.0)
    q0 = _on_ring(fleet, [0.1, -1.5, -3.2, -4.6], offset=1.0)
    order, psi = splay_phases(fleet, q0)
    step = np.mod(psi[order][:-1] - psi[order][1:], 2 * math.pi)
    assert np.allclose(step, math.pi / 2)  # evenly spaced, in the order of the starts
    psi0 = np.asarray(ring_phase(fleet.ring, q0[:, 0], q0[:, 1]))
    moved = np.abs(np.angle(np.exp(1j * (psi - psi0))))
    for turn in np.linspace(-0.5, 0.5, 11):  # no rotation of the pattern is nearer
        other = np.abs(np.angle(np.exp(1j * (psi + turn - psi0))))
        assert np.sum(moved**2) <= np.sum(other**2) + 1e-9
    traj = run_method("circle-splay", fleet, q0, _refs(fleet, q0), config, safety=None)
    r_ref = np.hypot(traj.signals["x_r"], traj.signals["y_r"])
    assert np.allclose(r_ref, fleet.ring.rho)  # the references never leave the ring
    assert spacing_errors(traj, fleet.ring)[-1] < 2.0


@pytest.mark.parametrize("method", METHODS)
def test_every_method_runs_from_the_same_starts_within_the_same_limits(method: str) -> None:
    sc = load_scenario("fleet-splay", ["sim.t_final=4"])
    setup = build_fleet(sc)
    fleet = setup.fleet
    traj = run_method(method, fleet, setup.q0, setup.s0, build_sim(sc), safety=fleet.safety)
    sig = traj.signals
    assert np.array_equal(np.stack((sig["x"][:, 0], sig["y"][:, 0]), -1), setup.q0[:, :2])
    assert np.max(np.abs(sig["v"])) <= fleet.v_limit + 1e-12
    assert np.max(np.abs(sig["omega"])) <= fleet.omega_limit + 1e-12
    assert traj.safe_distance == fleet.safety.safe_distance  # the filter is on for every method
    assert traj.params["method"] == method


def test_method_setup_refuses_an_unknown_method_and_bad_gains() -> None:
    fleet, _ = _setup(3, 1.0)
    q0 = _on_ring(fleet, [0.0, 2.0, 4.0])
    with pytest.raises(ConfigError, match="method"):
        method_setup("boids", fleet, q0, _refs(fleet, q0), BaselineGains())
    with pytest.raises(ConfigError, match="paley_kappa"):
        BaselineGains(paley_kappa=0.0)
    with pytest.raises(ConfigError, match="dcf_graph"):
        BaselineGains(dcf_graph="star")  # type: ignore[arg-type]


def test_the_table_builder_gives_real_numbers_for_every_method() -> None:
    ep = Episode("fleet-splay", 3, 0, True, ("fleet.n=3", "fleet.start_seed=0", "sim.t_final=6"))
    rows = run_episode(ep)
    assert [r["method"] for r in rows] == list(METHODS)
    for r in rows:
        for key in ("collisions", "min_distance", "peak_abs_v", "peak_abs_omega",
                    "final_max_gap_error_deg", "peak_slowdown", "peak_deceleration"):  # fmt: skip
            assert np.isfinite(r[key]), (r["method"], key)
        assert 0.0 < r["peak_abs_v"] <= 2.0
        assert r["min_distance"] > 0.3
    # circle-splay's references start in their slots; it is spaced first
    by = {r["method"]: r for r in rows}
    assert (
        by["circle-splay"]["final_max_gap_error_deg"]
        < by["uncoordinated"]["final_max_gap_error_deg"]
    )
    summary = summarize(rows + rows)
    assert len(summary) == len(METHODS)
    assert all(s["episodes"] == 2 for s in summary)
    table = markdown_table(summary)
    assert table.count("\n") == len(METHODS) + 2
    assert "| fleet-splay | on | ours |" in table


def test_baseline_metrics_of_one_robot_are_spacing_free() -> None:
    fleet, config = _setup(1, 3.0)
    q0 = _on_ring(fleet, [0.0])
    traj = run_method("ours", fleet, q0, _refs(fleet, q0), config, safety=None)
    m = baseline_metrics(traj, ring=build_ring(load_scenario("fleet-splay")), mu=0.5)
    assert m["time_to_spacing"] == 0.0
    assert m["collisions"] == 0
    assert math.isinf(m["min_distance"])
