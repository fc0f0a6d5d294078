"""The event-driven Filippov engine against its own claims and against the sampled engine."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from ringnav.core.errors import ConfigError
from ringnav.dispatch import simulate
from ringnav.scenarios.build import build_loop, build_sim
from ringnav.scenarios.loader import load_scenario
from ringnav.sim.filippov import EVENT_KINDS, simulate_filippov, sliding_intervals
from ringnav.sim.loop import SimConfig
from ringnav.sim.trajectory import Trajectory

#: fig3 with ks below max |d1|: the solution leaves and re-enters the surface.
WEAK = ["controller.ks=0.1"]
#: fig3 from a far start with a small ks: a crossing, then sliding, leaving, sliding.
CROSSING = ["controller.ks=0.5", "robot.y0=-1", "robot.theta0=pi", "sim.t_final=3.5"]


def filippov(name: str, *overrides: str) -> Trajectory:
    sc = load_scenario(name, ["sim.method=filippov", *overrides])
    return simulate_filippov(build_loop(sc), build_sim(sc))


def sampled(name: str, *overrides: str) -> tuple[Trajectory, np.ndarray]:
    """A sampled run and the value its controller used for sign(e1) at each sample."""
    sc = load_scenario(name, list(overrides))
    loop = build_loop(sc)
    traj = simulate(loop, build_sim(sc))
    e = np.stack((traj.e1, traj.e2, traj.e3), axis=-1)
    s, _ = loop.controller.sign_value(e, traj.omega, traj.dt)  # type: ignore[attr-defined]
    return traj, np.asarray(s)


def final_state(traj: Trajectory) -> np.ndarray:
    return np.array([traj.x[-1], traj.y[-1], traj.theta[-1], traj.x_r[-1], traj.y_r[-1]])


@pytest.mark.parametrize(
    ("name", "overrides"),
    [
        ("fig2", ["sim.t_final=4"]),
        ("fig3", ["sim.t_final=4"]),
        ("fig3", [*WEAK, "sim.t_final=8"]),
        ("fig3", CROSSING),
        ("fig4", ["sim.t_final=3"]),
    ],
)
def test_e1_is_held_at_zero_while_sliding(name: str, overrides: list[str]) -> None:
    traj = filippov(name, *overrides)
    assert traj.ok
    intervals = sliding_intervals(traj)
    assert intervals, "the run should slide"
    for t0, t1 in intervals:
        inside = (traj.t > t0) & (traj.t <= t1)
        assert inside.any()
        assert np.max(np.abs(traj.e1[inside])) <= 1e-9
    outside = ~np.any([(traj.t > a) & (traj.t <= b) for a, b in intervals], axis=0)
    # Off the surface the recorded v used sign(e1) = +-1 on the side e1 is on.
    sc = load_scenario(name, overrides)
    k1, ks = sc["controller.k1"], sc["controller.ks"]
    sigma = (traj.v - k1 * traj.e1 - traj.v_r * np.cos(traj.e3)) / ks
    np.testing.assert_allclose(sigma[outside], np.sign(traj.e1[outside]), atol=1e-9)
    assert np.all(traj.e1[outside] != 0)


def test_events_are_ordered_and_typed() -> None:
    traj = filippov("fig3", *WEAK, "sim.t_final=8")
    kinds = [ev.kind for ev in traj.events]
    assert set(kinds) <= set(EVENT_KINDS)
    assert kinds == ["enter_sliding", "leave_sliding", "enter_sliding", "leave_sliding"]
    times = [ev.t for ev in traj.events]
    assert times == sorted(times)


def test_equivalent_control_recorded_while_sliding() -> None:
    """Sliding v is (26) with sign(e1) = a / ks, so |v - v_r cos e3| <= ks."""
    traj = filippov("fig3", "sim.t_final=3")
    (t0, t1), *_ = sliding_intervals(traj)
    inside = (traj.t > t0) & (traj.t <= t1)
    ks = 2.5
    a = traj.e2 * (traj.omega + traj.d2) - traj.d1
    np.testing.assert_allclose(
        traj.v[inside], (a + traj.v_r * np.cos(traj.e3))[inside], rtol=1e-12, atol=1e-12
    )
    assert np.all(np.abs(a[inside]) < ks)


STEPS = (4e-3, 2e-3, 1e-3)


def test_crossing_then_sliding() -> None:
    traj = filippov("fig3", *CROSSING)
    kinds = [ev.kind for ev in traj.events]
    assert kinds == ["cross", "enter_sliding", "leave_sliding", "enter_sliding"]
    t_cross = traj.events[0].t
    before, after = traj.e1[traj.t < t_cross][-1], traj.e1[traj.t > t_cross][0]
    assert before * after < 0


def sampled_intervals(t: np.ndarray, s: np.ndarray) -> list[tuple[float, float]]:
    """Maximal runs of samples where the implicit law is inside its band (|s| < 1)."""
    idx = np.flatnonzero(np.abs(s) < 1)
    breaks = np.flatnonzero(np.diff(idx) > 1)
    starts, ends = np.r_[idx[0], idx[breaks + 1]], np.r_[idx[breaks], idx[-1]]
    return [(float(t[a]), float(t[b])) for a, b in zip(starts, ends, strict=True)]


@pytest.mark.parametrize("overrides", [[*WEAK, "sim.t_final=1.5"], CROSSING])
def test_sliding_intervals_agree_with_the_implicit_sampled_mode_as_dt_shrinks(
    overrides: list[str],
) -> None:
    """The sampled implicit law slides (|s| < 1) on intervals that converge to Filippov's."""
    ref = np.array(sliding_intervals(filippov("fig3", *overrides, "sim.dt=0.0005")))
    errors = []
    for h in STEPS:
        traj, s = sampled("fig3", *overrides, f"sim.dt={h}", "controller.sign=implicit")
        got = np.array(sampled_intervals(traj.t, s))
        assert got.shape == ref.shape
        errors.append(float(np.max(np.abs(got - ref))))
    assert errors[0] > errors[1] > errors[2]
    assert errors[-1] < 5 * STEPS[-1]


@pytest.mark.parametrize("name", ["fig2", "fig3"])
def test_entry_time_agrees_with_the_explicit_sampled_mode(name: str) -> None:
    """The first sign change of e1 under the paper's explicit law tends to enter_sliding."""
    ref = filippov(name, "sim.t_final=0.2")
    t_in = ref.events[0].t
    assert ref.events[0].kind == "enter_sliding"
    errors = []
    for h in (4e-3, 1e-3, 2.5e-4):
        traj, _ = sampled(name, "sim.t_final=0.2", f"sim.dt={h}")
        k = int(np.flatnonzero(np.sign(traj.e1[1:]) != np.sign(traj.e1[:-1]))[0])
        errors.append(abs(traj.t[k] - t_in))
        assert errors[-1] <= 2 * h
    assert errors[0] > errors[1] > errors[2]


@pytest.mark.parametrize("name", ["fig2", "fig3"])
def test_sampled_implicit_converges_to_filippov(name: str) -> None:
    ref = final_state(filippov(name, "sim.t_final=1.5", "sim.dt=0.0005"))
    errors = [
        np.linalg.norm(
            final_state(
                sampled(name, "sim.t_final=1.5", f"sim.dt={h}", "controller.sign=implicit")[0]
            )
            - ref
        )
        for h in STEPS
    ]
    assert errors[0] > errors[1] > errors[2]
    assert errors[0] / errors[2] > 2.5  # about first order


@pytest.mark.parametrize("name", ["fig2", "fig3"])
def test_final_state_error_falls_with_the_tolerance(name: str) -> None:
    ref = final_state(filippov(name, "sim.t_final=3", "sim.rtol=1e-12", "sim.atol=1e-14"))
    errors = [
        np.linalg.norm(
            final_state(
                filippov(name, "sim.t_final=3", f"sim.rtol={tol}", f"sim.atol={tol * 1e-3}")
            )
            - ref
        )
        for tol in (1e-4, 1e-6, 1e-8)
    ]
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 1e-6


def test_filippov_refuses_what_it_does_not_model() -> None:
    with pytest.raises(ConfigError, match=r"^rtol: .* when method = 'filippov'"):
        SimConfig(t_final=1.0, method="filippov")
    config = SimConfig(t_final=1.0, method="filippov", rtol=1e-8, atol=1e-10)
    for sign in ("saturation", "implicit"):
        sampled_law = build_loop(load_scenario("fig2", [f"controller.sign={sign}"]))
        with pytest.raises(ConfigError, match=r"controller\.sign"):
            simulate_filippov(sampled_law, config)
    with pytest.raises(ConfigError, match=r"maneuver\.exit_angle"):
        simulate_filippov(build_loop(load_scenario("exit", ["controller.sign=explicit"])), config)
    loop = build_loop(load_scenario("fig2"))
    batch = dataclasses.replace(loop, q0=np.stack([loop.q0, loop.q0]), s0=np.stack([loop.s0] * 2))
    with pytest.raises(ConfigError, match="no batch"):
        simulate_filippov(batch, config)


def test_progress_and_divergence() -> None:
    calls: list[tuple[int, int]] = []
    sc = load_scenario("fig2", ["sim.method=filippov", "sim.t_final=0.5"])
    traj = simulate_filippov(
        build_loop(sc), build_sim(sc), progress=lambda d, n: calls.append((d, n))
    )
    assert calls[-1] == (500, 500)
    assert [d for d, _ in calls] == sorted(d for d, _ in calls)
    # The robot starts 3.11 m from the centre: beyond a 3 m divergence radius.
    config = dataclasses.replace(build_sim(sc), divergence_radius=3.0)
    stopped = simulate_filippov(build_loop(sc), config)
    assert not stopped.ok
    assert "diverged" in stopped.message
    assert np.all(np.isnan(stopped.x))
    assert traj.ok


def test_same_signals_as_the_sampled_engine() -> None:
    f = filippov("fig2", "sim.t_final=0.5")
    s, _ = sampled("fig2", "sim.t_final=0.5")
    assert set(f.signals) == set(s.signals)
    np.testing.assert_array_equal(f.t, s.t)
    assert all(np.all(np.isfinite(v)) for v in f.signals.values())
    assert np.abs(f.e1[0] - s.e1[0]) < 1e-15
