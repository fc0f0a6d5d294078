"""The compiled fleet kernel against the numpy fleet loop (``fleet/simulate.py``), the reference.

Seeded episodes of the bundled fleets, with the safety filter acting, robots
joining (their weights ramping in), robots held off the ring for admission and
released into their slots (``fleet.hold_gap``), all-to-all coupling and both
disturbance kinds: every recorded signal and every streamed metric agree to
1e-12; the flags of the filter and the join weights are equal. What the kernel
does not model is refused with one line naming the field.

The filter's projection can be ill-conditioned (two nearly parallel barrier
lines: a vertex divides by a small determinant), so an ulp of difference grows
where robots crowd. Both engines run one filter (:func:`ringnav.fleet.safety.filter_inputs`)
and the kernel is bound to the numpy loop's elementary functions
(:data:`ringnav.fleet.kernel_numba._FLEET_ENV`), so what is left is the order of a
few sums (1e-13 at most).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from ringnav.core.errors import ConfigError
from ringnav.fleet import simulate_fleet
from ringnav.fleet.batch import (
    EPISODE_METRICS,
    pack_episode,
    record_episode,
    resolve_backend,
    simulate_episodes,
)
from ringnav.fleet.kernel import RECORD_SIGNALS
from ringnav.fleet.metrics import fleet_metrics
from ringnav.scenarios.build import build_sim
from ringnav.scenarios.build_fleet import build_fleet
from ringnav.scenarios.loader import load_scenario
from ringnav.sim.loop import SimConfig

BACKEND = resolve_backend("auto")  # the compiled kernel when numba is installed
#: Largest difference allowed per signal (the filter's flags and the join weights: none).
ATOL = 1e-12
TOLERANCE = {"filtered": 0.0, "infeasible": 0.0, "heard": 0.0}

MERGE_STARTS = (
    "fleet.starts=[[2.0, 0.0, -1.5708], [0.0, 2.0, 0.0], [-2.0, 0.0, 1.5708], "
    "[0.0, -2.0, 3.1416], [2.7, 0.9, 3.1416]]"
)
CASES = {
    "splay-filter": ("fleet-splay", ["sim.t_final=4"]),
    "all-to-all-sinusoid": (
        "fleet-splay",
        [
            "sim.t_final=6",
            "fleet.n=7",
            "fleet.coupling=all",
            "fleet.start_seed=11",
            "fleet.safety=false",
            "disturbance.kind=sinusoid",
            "disturbance.d1_amplitude=0.1",
            "disturbance.d1_frequency=1.3",
            "disturbance.d2_amplitude=0.2",
            "disturbance.d2_frequency=0.7",
            "disturbance.d2_phase=0.4",
        ],
    ),
    "merge-join-random": (
        "fleet-merge",
        [
            "sim.t_final=16",
            MERGE_STARTS,
            "fleet.join_time=2",
            "fleet.join_phase=0.6",
            "disturbance.kind=random",
            "disturbance.d1_amplitude=0.05",
            "disturbance.d2_amplitude=0.1",
            "disturbance.hold=0.5",
            "disturbance.seed=4",
        ],
    ),
    # fleet-50's admission (hold_gap = 1 m, all-to-all, filter on) with 6 robots: four
    # hold within 10 s, one of them is released into its slot and joins.
    "admission": ("fleet-50", ["fleet.n=6", "sim.t_final=10"]),
}


def _setup(name: str) -> tuple[Any, SimConfig]:
    base, sets = CASES[name]
    sc = load_scenario(base, sets)
    return build_fleet(sc), build_sim(sc)


@pytest.fixture(scope="module", params=sorted(CASES))
def agreement(request: pytest.FixtureRequest) -> tuple[str, Any, Any, Any, Any, str]:
    """One case run by the numpy loop and by the kernel (with its record)."""
    setup, cfg = _setup(request.param)
    traj = simulate_fleet(setup.fleet, setup.q0, setup.s0, cfg)
    episode = pack_episode(setup.fleet, setup.q0, setup.s0)
    rec, m, status = record_episode(episode, cfg, backend=BACKEND)
    return request.param, setup, traj, rec, m, status


def test_signals_agree(agreement: tuple[str, Any, Any, Any, Any, str]) -> None:
    name, _, traj, rec, _, status = agreement
    assert traj.ok
    assert status == "ok"
    for j, sig in enumerate(RECORD_SIGNALS):
        ours, ref = rec[:, :, j].T, traj.signals[sig]
        # the numpy record unwraps the heading, the kernel's is wrapped
        diff = np.angle(np.exp(1j * (ours - ref))) if sig == "theta" else ours - ref
        err = float(np.nanmax(np.abs(diff)))
        assert err <= TOLERANCE.get(sig, ATOL), f"{name}: {sig} differs by {err:.3g}"
    # What each case is there for actually happens.
    if name == "splay-filter":
        assert np.max(traj.signals["filtered"]) == 1.0  # the filter acts
    if name == "admission":
        held = traj.signals["lambda"] == 0.0  # a held reference stands still
        assert held.any(axis=1).sum() >= 2
        after = [np.any(~h[np.argmax(h) :]) for h in held if h.any()]
        assert any(after)  # ... and one is released
    if name == "merge-join-random":
        heard = traj.signals["heard"][4]  # the entering robot joins, its weight ramping in
        assert heard[0] == 0.0
        assert heard[-1] == 1.0
        assert np.any((heard > 0.0) & (heard < 1.0))


def test_metrics_agree(agreement: tuple[str, Any, Any, Any, Any, str]) -> None:
    name, setup, traj, _, m, _ = agreement
    ref = fleet_metrics(traj, ring=setup.fleet.ring, mu=setup.fleet.oscillator.mu)
    for i, key in enumerate(EPISODE_METRICS):
        a, b = float(m[i]), float(ref[key])
        if math.isnan(b):
            assert math.isnan(a), f"{name}: {key} = {a}, numpy NaN"
        else:
            assert a == pytest.approx(b, rel=ATOL, abs=ATOL), f"{name}: {key}"


def test_batch_of_episodes_is_each_episode() -> None:
    """Episodes of different N in one call: each row is its own episode's metrics."""
    eps, cfg = [], None
    for n, seed in ((3, 1), (2, 5), (3, 2)):
        sc = load_scenario(
            "fleet-splay", ["sim.t_final=3", f"fleet.n={n}", f"fleet.start_seed={seed}"]
        )
        setup, cfg = build_fleet(sc), build_sim(sc)
        eps.append(pack_episode(setup.fleet, setup.q0, setup.s0))
    assert cfg is not None
    m, status = simulate_episodes(eps, cfg, backend=BACKEND)
    assert status == ["ok", "ok", "ok"]
    serial, _ = simulate_episodes(eps, cfg, backend=BACKEND, threads=1)  # as in a Dask worker
    np.testing.assert_array_equal(serial, m)
    for i, e in enumerate(eps):
        _, one, _ = record_episode(e, cfg, backend=BACKEND)
        np.testing.assert_array_equal(m[i], one)


def test_refuses_what_it_does_not_model() -> None:
    sc = load_scenario("fleet-splay", ["controller.observer_gain=0.5"])
    setup = build_fleet(sc)
    with pytest.raises(ConfigError, match=r"controller\.observer_gain"):
        pack_episode(setup.fleet, setup.q0, setup.s0)
    sc = load_scenario("fleet-splay", ["sim.method=filippov", "sim.rtol=1e-6", "sim.atol=1e-8"])
    setup = build_fleet(load_scenario("fleet-splay"))
    with pytest.raises(ConfigError, match=r"sim\.method"):
        record_episode(pack_episode(setup.fleet, setup.q0, setup.s0), build_sim(sc))
    # Admission (fleet.hold_gap) is modelled: the "admission" case checks it agrees.
    held = build_fleet(load_scenario("fleet-50", ["fleet.n=4"]))  # hold_gap = 1 m
    assert pack_episode(held.fleet, held.q0, held.s0).params.hold_gap == 1.0


def test_projection_is_the_numpy_filters() -> None:
    """The kernel's projection (its candidates, the bound that rules vertices out, the
    least-violation scan) chooses what :func:`ringnav.fleet.safety.project_polygon`
    chooses, on seeded polygons with nearly parallel lines, far bounds and empty ones."""
    from ringnav.fleet.safety import N_FILTER_ROWS, project_polygon, project_rows

    rng = np.random.default_rng(7)
    box_a = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    box_b = np.array([2.0, 2.0, 0.15, 0.15])
    seen = {"feasible": 0, "infeasible": 0}
    for _ in range(3000):
        m_soft = int(rng.integers(0, 9))
        ang = rng.uniform(-np.pi, np.pi, m_soft)
        if m_soft >= 2 and rng.random() < 0.3:
            ang[1] = ang[0] + rng.choice([1e-4, 1e-7, 1e-10])
        a = np.concatenate((np.stack((np.cos(ang), np.sin(ang)), axis=-1), box_a))
        b = np.concatenate((rng.normal(0.2, 0.5, m_soft) * rng.choice([1e-3, 1.0, 10.0]), box_b))
        hard = np.arange(a.shape[0]) >= m_soft
        z0 = np.array([rng.normal(0.0, 2.0), rng.normal(0.0, 0.3)])
        fr = np.zeros((N_FILTER_ROWS, a.shape[0]))
        fr[0], fr[1], fr[2], fr[3] = a[:, 0], a[:, 1], b, hard
        zx, zy, feasible = project_rows(z0[0], z0[1], fr, a.shape[0])
        z, feasible_np = project_polygon(z0, a, b, hard=hard)
        assert feasible == feasible_np
        np.testing.assert_allclose((zx, zy), z, rtol=1e-9, atol=1e-9)
        seen["feasible" if feasible else "infeasible"] += 1
    assert min(seen.values()) > 100  # both outcomes are exercised


def test_ringnav_run_takes_the_kernel(monkeypatch: pytest.MonkeyPatch) -> None:
    """``ringnav run`` of a fleet runs on the compiled kernel when numba is installed, with
    every signal of the numpy loop and the metrics computed from them as from its."""
    pytest.importorskip("numba")
    import ringnav.drivers.fleet_run as fleet_run
    import ringnav.fleet

    sc = load_scenario("fleet-merge", ["sim.t_final=6"])
    slow = fleet_run.run_fleet(sc, engine="numpy")

    def never(*args: object, **kwargs: object) -> None:
        raise AssertionError("ran the numpy loop")

    monkeypatch.setattr(ringnav.fleet, "simulate_fleet", never)  # what the fleet engine runs
    fast = fleet_run.run_fleet(sc)
    a, b = fast.trajectory, slow.trajectory
    assert list(a.signals) == list(b.signals)
    np.testing.assert_array_equal(a.t, b.t)
    np.testing.assert_array_equal(a.order, b.order)
    for name in b.signals:
        tol = TOLERANCE.get(name, ATOL)
        np.testing.assert_allclose(a.signals[name], b.signals[name], rtol=0, atol=tol, err_msg=name)
    assert a.status == b.status
    robots_a, robots_b = fast.metrics.pop("robots"), slow.metrics.pop("robots")
    assert fast.metrics.keys() == slow.metrics.keys()
    assert fast.metrics["status"] == slow.metrics["status"] == "ok"
    for key, want in slow.metrics.items():
        if key != "status":
            assert fast.metrics[key] == pytest.approx(want, rel=ATOL, abs=ATOL, nan_ok=True), key
    assert len(robots_a) == len(robots_b)
    with pytest.raises(ConfigError, match="engine"):
        fleet_run.run_fleet(sc, engine="kernel")


def test_the_numpy_loop_and_the_kernel_run_one_source(monkeypatch: pytest.MonkeyPatch) -> None:
    """The fleet's formulas are one source: the kernel compiles the very functions the
    numpy loop calls (so a mutation of one changes both engines; docs/EXTENDING.md)."""
    from ringnav.fleet import coordinate, kernel, model, phase, safety

    assert kernel.filter_inputs is safety.filter_inputs
    assert kernel.consensus_slots is phase.consensus_slots
    assert kernel.heard_links is phase.heard_links
    assert kernel.join_step is model.join_step is coordinate.join_step
    assert kernel.admit is model.admit
    calls: dict[str, int] = {}
    for module, name in (
        (safety, "filter_inputs"),
        (phase, "consensus_slots"),
        (model, "admit"),
        (model, "arrival_lead"),
    ):
        original = getattr(module, name)

        def spy(*args: Any, _name: str = name, _fn: Any = original) -> Any:
            calls[_name] = calls.get(_name, 0) + 1
            return _fn(*args)

        monkeypatch.setattr(module, name, spy)
    sc = load_scenario("fleet-50", ["fleet.n=6", "sim.t_final=1"])  # held robots, the filter
    setup, cfg = build_fleet(sc), build_sim(sc)
    simulate_fleet(setup.fleet, setup.q0, setup.s0, cfg)
    assert set(calls) == {"filter_inputs", "consensus_slots", "admit", "arrival_lead"}
