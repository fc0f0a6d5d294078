"""The entry benchmark end to end on a tiny subset, its metrics and its CLI."""

from __future__ import annotations

import csv
import dataclasses
import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure

from ringnav.benchmark import (
    METHODS,
    BenchmarkConfig,
    BenchmarkSetup,
    StartSet,
    benchmark,
    method_named,
    replica_setup,
    run_benchmark,
)
from ringnav.benchmark.metrics import run_metrics, saturated
from ringnav.benchmark.scenario import benchmark_inputs, benchmark_scenario
from ringnav.cli import main
from ringnav.controllers.base import InputLimits
from ringnav.core.errors import ConfigError
from ringnav.core.provenance import scenario_hash
from ringnav.core.units import UNITS
from ringnav.plants.disturbances import PiecewiseConstantRandom
from ringnav.references.ring import Ring
from ringnav.scenarios.loader import parse_assignment
from ringnav.sim.trajectory import SIGNALS, Trajectory
from ringnav.viz.layout import unreadable


def test_start_set_is_directions_by_distances_by_headings() -> None:
    s = StartSet(ring=Ring(rho=2.0))
    q0 = s.poses()
    assert q0.shape == (72, 3)
    r = np.hypot(q0[:, 0], q0[:, 1])
    assert sorted(set(np.round(r / 2.0, 9))) == [1.2, 2.0, 4.0]
    rows = s.table()
    toward = next(row for row in rows if row["heading"] == "toward")
    # Toward the centre: the heading points at the origin.
    heading = np.array([np.cos(toward["theta0"]), np.sin(toward["theta0"])])
    pos = np.array([toward["x0"], toward["y0"]])
    assert heading @ (-pos) == pytest.approx(np.linalg.norm(pos))
    with pytest.raises(ConfigError, match="distances"):
        StartSet(ring=Ring(rho=2.0), distances=(0.5,))
    with pytest.raises(ConfigError, match="headings"):
        StartSet(ring=Ring(rho=2.0), headings=("sideways",))


def test_every_method_reaches_the_ring_from_2_rho() -> None:
    starts = StartSet(
        ring=Ring(rho=2.0), n_directions=2, distances=(2.0,), headings=("toward",), offset=0.4
    )
    calls: list[tuple[int, int]] = []
    res = run_benchmark(
        setup=BenchmarkSetup(),
        starts=starts,
        # the slowest method (smc-vdp) is on the ring after 8.5 s
        config=BenchmarkConfig(t_final=12.0, dt=4e-3),
        progress=lambda done, total: calls.append((done, total)),
    )
    assert set(res.results) == {m.name for m in METHODS}
    # progress in runs (methods x starts), never backwards
    total = 2 * len(METHODS)
    assert {t for _, t in calls} == {total}
    assert sorted({d for d, _ in calls}) == list(range(0, total + 1, 2))
    assert [d for d, _ in calls] == sorted(d for d, _ in calls)
    for name, r in res.results.items():
        assert np.all(r.metrics["success"]), name
        assert np.all(np.isfinite(r.metrics["time_to_ring"])), name
        want = "ccw" if name == "smc-circle-paper" else "cw"
        assert np.all(r.metrics["circulation"] == want), name
        # Identical limits for all: nobody exceeds them.
        assert np.all(r.metrics["peak_abs_v"] <= 3.0 + 1e-12), name
        assert np.all(r.metrics["peak_abs_omega"] <= 6.0 + 1e-12), name


def test_benchmark_writes_tables_and_plots(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import ringnav.benchmark.figures as viz

    figures: list[Figure] = []
    save = viz.save_figure
    monkeypatch.setattr(
        viz, "save_figure", lambda fig, path, **kw: (figures.append(fig), save(fig, path, **kw))
    )
    starts = StartSet(
        ring=Ring(rho=2.0), n_directions=1, distances=(1.2, 4.0), headings=("toward", "away")
    )
    methods = [method_named("gvf"), method_named("smc-vdp-gov")]
    res = benchmark(
        tmp_path,
        starts=starts,
        config=BenchmarkConfig(t_final=4.0, dt=4e-3),
        methods=methods,
    )
    assert set(res.results) == {"gvf", "smc-vdp-gov"}
    with (tmp_path / "runs.csv").open() as fh:
        runs = list(csv.DictReader(fh))
    assert len(runs) == 2 * 4
    assert {"method", "heading", "distance", "success", "saturated_s", "tv_omega"} <= set(runs[0])
    with (tmp_path / "summary.csv").open() as fh:
        summary = list(csv.DictReader(fh))
    assert [r["distance"] for r in summary] == ["all", "all", "1.2", "1.2", "4", "4"]
    assert {r["success"] for r in runs} <= {"0", "1"}
    for name, rows in (("runs", runs), ("summary", summary)):  # a unit for every column
        units = json.loads((tmp_path / f"{name}.units.json").read_text())
        assert list(units) == list(rows[0])
        assert units == {column: UNITS[column] for column in rows[0]}
    assert (units["time_to_ring_median"], units["effort_omega2_median"]) == ("s", "rad^2/s")
    md = (tmp_path / "summary.md").read_text()
    assert "| gvf |" in md
    assert "## Starts at 4 rho" in md
    assert (tmp_path / "setup.json").is_file()
    pngs = sorted((tmp_path / "plots").glob("start*.png"))
    assert len(pngs) == 3  # one per distance, plus the farthest facing away
    assert all(p.stat().st_size > 1000 for p in pngs)
    assert len(figures) == 3
    for fig in figures:
        assert unreadable(fig) == [], fig.get_suptitle()


def _traj(x: np.ndarray, y: np.ndarray, v: np.ndarray, w: np.ndarray, dt: float) -> Trajectory:
    n = x.shape[-1]
    sig = {k: np.zeros_like(x) for k in SIGNALS}
    sig.update({"t": np.arange(n) * dt, "x": x, "y": y, "v": v, "omega": w})
    return Trajectory(signals=sig, status=np.array(["ok"] * x.shape[0]))


def test_metrics_on_a_hand_made_run() -> None:
    # Radially in from 3 m to the ring (rho = 2), overshoot to 1.9 m, back to 2 m.
    r = np.concatenate([np.linspace(3.0, 2.0, 11), [1.9, 1.95, 2.0, 2.0, 2.0]])[None, :]
    x, y = r, np.zeros_like(r)
    v = np.full_like(r, 1.0)
    v[0, 3] = 3.0  # on the limit for one sample
    w = np.zeros_like(r)
    w[0, 5] = -2.0
    lim = InputLimits(max_v=3.0, max_omega=6.0)
    m = run_metrics(_traj(x, y, v, w, 0.5), ring=Ring(rho=2.0), limits=lim)
    assert m["success"][0]
    assert m["peak_dist_after_reach"][0] == pytest.approx(0.1)
    assert m["time_to_ring"][0] == pytest.approx(13 * 0.5)
    assert m["peak_abs_v"][0] == 3.0
    assert m["tv_v"][0] == pytest.approx(4.0)
    assert m["tv_omega"][0] == pytest.approx(4.0)
    assert m["effort_omega2"][0] == pytest.approx(4.0 * 0.5)
    assert m["saturated_s"][0] == pytest.approx(0.5)
    # Last quarter: the final 4 samples, 1.95 m to 2 m from the centre.
    assert m["residual_last_quarter"][0] == pytest.approx(0.05)


def test_saturation_detects_the_wheel_limit() -> None:
    lim = InputLimits(max_v=3.0, max_omega=6.0, max_wheel_speed=20.0)
    v = np.array([1.0, 20.0 * 0.066 - 0.1 * 2.0])
    w = np.array([0.0, 2.0])
    np.testing.assert_array_equal(saturated(v, w, lim), [False, True])


def test_mujoco_plant_runs_the_methods_on_the_replica() -> None:
    pytest.importorskip("mujoco")
    setup = replica_setup()
    starts = StartSet(ring=setup.ring, n_directions=1, distances=(2.0,), headings=("along",))
    calls: list[tuple[int, int]] = []
    res = run_benchmark(
        setup=setup,
        starts=starts,
        config=BenchmarkConfig(t_final=15.0, dt=2e-3, plant="mujoco"),
        methods=[method_named("smc-vdp-gov"), method_named("gvf")],
        progress=lambda done, total: calls.append((done, total)),
    )
    assert sorted(set(calls)) == [(0, 2), (1, 2), (2, 2)]  # each start on the replica
    for name, r in res.results.items():
        assert np.all(np.isfinite(r.x)), name
        # the replica, sensors and estimator in the loop still bring it onto the ring
        final_radius = np.hypot(r.x[:, -1], r.y[:, -1])
        assert np.all(np.abs(final_radius - setup.ring.rho) < 0.05), name
        assert np.all(r.metrics["peak_abs_v"] <= 1.0 + 1e-9), name


def test_cli_refuses_an_unknown_method(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["benchmark", "--out", str(tmp_path), "--methods", "magic"]) == 2
    assert "unknown method 'magic'" in capsys.readouterr().err


def test_disturbance_option_reaches_every_run() -> None:
    starts = StartSet(ring=Ring(rho=2.0), n_directions=1, distances=(1.2,), headings=("along",))
    kw = {"setup": BenchmarkSetup(), "starts": starts, "methods": [method_named("gvf")]}
    nominal = run_benchmark(config=BenchmarkConfig(t_final=8.0, dt=4e-3), **kw)
    disturbed = run_benchmark(
        config=BenchmarkConfig(t_final=8.0, dt=4e-3, disturbance="fig3"), **kw
    )
    assert nominal.results["gvf"].metrics["residual_last_quarter"][0] < 1e-4
    assert disturbed.results["gvf"].metrics["residual_last_quarter"][0] > 5e-3
    with pytest.raises(ConfigError, match="disturbance"):
        BenchmarkConfig(disturbance="wind")  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="plant"):
        BenchmarkConfig(plant="gazebo")  # type: ignore[arg-type]


def test_the_benchmark_scenario_is_todays_set_up() -> None:
    # `ringnav benchmark` without --set runs exactly the bundled set-ups.
    assert benchmark_inputs(benchmark_scenario()) == (BenchmarkSetup(), BenchmarkConfig())
    if importlib.util.find_spec("mujoco") is not None:
        assert benchmark_inputs(benchmark_scenario("mujoco")) == (
            replica_setup(),
            BenchmarkConfig(plant="mujoco"),
        )
    _, config = benchmark_inputs(benchmark_scenario("kinematic", "fig3"))
    assert config == BenchmarkConfig(disturbance="fig3")
    random = {"disturbance.kind": "random", "disturbance.d1_amplitude": 0.1}
    sc = benchmark_scenario().with_overrides(random)
    _, config = benchmark_inputs(sc)
    assert isinstance(config.disturbance_model(), PiecewiseConstantRandom)


def _observed(gain: float, plant: str) -> np.ndarray:
    sc = benchmark_scenario(plant, "fig3" if plant == "kinematic" else "none")  # type: ignore[arg-type]
    setup, config = benchmark_inputs(
        sc.with_overrides({"controller.observer_gain": gain, "sim.t_final": 1.0})
    )
    starts = StartSet(ring=setup.ring, n_directions=1, distances=(1.5,), headings=("along",))
    res = run_benchmark(
        setup=setup,
        starts=starts,
        config=dataclasses.replace(config, keep_every=1),
        methods=[method_named("smc-vdp-gov"), method_named("smc-vdp-gov-explicit")],
    )
    # the explicit method has no observer: its run is the same for every gain
    explicit = res.results["smc-vdp-gov-explicit"]
    return np.stack([res.results["smc-vdp-gov"].x, explicit.x])


@pytest.mark.parametrize("plant", ["kinematic", "mujoco"])
def test_the_observer_gain_changes_the_benchmark(plant: str) -> None:
    # The implicit law's drift observer carries its state through the sampled engine
    # (unicycle) and the runtime loop (replica) alike: its gain changes the run.
    if plant == "mujoco":
        pytest.importorskip("mujoco")
    off, on = _observed(0.0, plant), _observed(1.0, plant)
    assert np.all(np.isfinite(on))
    assert np.max(np.abs(on[0] - off[0])) > 1e-6
    np.testing.assert_array_equal(on[1], off[1])


def test_cli_set_changes_the_benchmark_or_refuses_the_key(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["benchmark", "--methods", "gvf", "--no-figures", "--quiet"]
    short = ["--set", "sim.t_final=2", "--set", "sim.dt=0.01"]
    assert main([*argv, "--out", str(tmp_path / "a"), *short]) == 0
    assert main([*argv, "--out", str(tmp_path / "b"), *short, "--set", "reference.rho=2.5"]) == 0
    a = json.loads((tmp_path / "a" / "setup.json").read_text())
    b = json.loads((tmp_path / "b" / "setup.json").read_text())
    assert (a["setup"]["ring"]["rho"], b["setup"]["ring"]["rho"]) == (2.0, 2.5)
    # the provenance names the benchmark scenario the command built, --set included
    sets = dict(parse_assignment(t) for t in ("sim.t_final=2", "sim.dt=0.01"))
    sc = benchmark_scenario("kinematic", "none").with_overrides(sets)
    assert a["provenance"]["scenario_sha256"] == scenario_hash(sc.values)
    assert b["provenance"]["scenario_sha256"] != a["provenance"]["scenario_sha256"]
    assert (tmp_path / "a" / "runs.units.json").is_file()
    assert b["config"]["t_final"] == 2.0
    assert (tmp_path / "a" / "summary.csv").read_text() != (
        tmp_path / "b" / "summary.csv"
    ).read_text()
    capsys.readouterr()
    for key, words in (
        ("robot.x0=1", "robot.x0: = 1.0 is not modelled by the benchmark engine"),
        ("reference.kind=circle", "reference.kind: = 'circle' is not modelled by the benchmark"),
        ("controller.phi=0.1", "controller.phi: = 0.1 applies to controller.sign = 'saturation'"),
        ("reference.v_max=0", "reference.v_max: must be > 0"),
        # The models and the run's options name their own fields; the user sees the keys.
        ("controller.k1=-1", "controller.k1: must be > 0, got -1.0"),
        ("controller.k3=-2", "controller.k3: must be > 0, got -2.0"),
        ("sim.dt=-1", "sim.dt: must be > 0, got -1.0"),
        ("sim.t_final=0", "sim.t_final: must be > 0, got 0.0"),
    ):
        assert main([*argv, "--out", str(tmp_path / "c"), "--set", key]) == 2, key
        err = capsys.readouterr().err
        assert err.count("\n") == 1, err
        assert words in err, err
    assert not (tmp_path / "c").exists()


def test_the_replica_refuses_a_disturbance() -> None:
    # It used to run the replica undisturbed and say "Disturbance: fig3".
    with pytest.raises(ConfigError, match="disturbed by its physics"):
        BenchmarkConfig(plant="mujoco", disturbance="fig3")
    from ringnav.benchmark.scenario import benchmark_inputs, benchmark_scenario

    with pytest.raises(
        ConfigError, match=r"disturbance\.kind: .*benchmark \(plant.kind = 'mujoco'\)"
    ):
        benchmark_inputs(
            benchmark_scenario("mujoco").with_overrides({"disturbance.kind": "random"})
        )
