"""``ringnav run`` of a fleet: its files, its figure and GIF, and a merge that keeps its bound."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from PIL import Image

from ringnav.cli import main
from ringnav.drivers.fleet_run import run_fleet
from ringnav.scenarios.loader import load_scenario


def test_cli_writes_per_robot_series_fleet_metrics_figure_and_gif(tmp_path: Path) -> None:
    out = tmp_path / "run"
    sets = ["sim.t_final=4.0", "sim.dt=0.02", "sim.max_step=0.02", "fleet.n=3"]
    args = ["run", "fleet-splay", "--out", str(out), "--animate", "--quiet"]
    assert main([*args, *[a for s in sets for a in ("--set", s)]]) == 0
    names = sorted(p.name for p in out.iterdir() if not p.name.startswith("."))
    assert names == [
        "animation.gif", "fleet.csv", "fleet.png", "fleet.units.json", "metrics.json",
        "robot_0.csv", "robot_0.units.json", "robot_1.csv", "robot_1.units.json", "robot_2.csv",
        "robot_2.units.json", "scenario.json",
    ]  # fmt: skip
    m = json.loads((out / "metrics.json").read_text())
    assert m["n_robots"] == 3
    assert len(m["robots"]) == 3
    assert m["collisions"] == 0
    fleet = np.genfromtxt(out / "fleet.csv", delimiter=",", names=True)
    assert fleet["min_distance"].min() == m["min_distance"]
    robot = np.genfromtxt(out / "robot_1.csv", delimiter=",", names=True)
    assert {"x", "v_nom", "lambda", "filtered", "heard"} <= set(robot.dtype.names or ())
    # every column of every CSV has its unit in the sidecar beside it, in column order
    for stem in ("fleet", "robot_0", "robot_2"):
        header = (out / f"{stem}.csv").read_text().splitlines()[0].split(",")
        units = json.loads((out / f"{stem}.units.json").read_text())
        assert list(units) == header
    assert json.loads((out / "robot_1.units.json").read_text())["v_nom"] == "m/s"
    assert json.loads((out / "fleet.units.json").read_text())["max_gap_error_deg"] == "degree"
    with Image.open(out / "animation.gif") as gif:
        assert gif.n_frames > 10
    # a rerun with fewer robots leaves no stale robot file
    sets[-1] = "fleet.n=2"
    assert main([*args, *[a for s in sets for a in ("--set", s)]]) == 0
    assert not (out / "robot_2.csv").exists()
    assert not (out / "robot_2.units.json").exists()


def test_a_fleet_of_one_runs_and_draws(tmp_path: Path) -> None:
    sets = ["sim.t_final=1.0", "sim.dt=0.02", "sim.max_step=0.02", "fleet.n=1"]
    code = main(["run", "fleet-splay", "--out", str(tmp_path), "--quiet",
                 *[a for s in sets for a in ("--set", s)]])  # fmt: skip
    assert code == 0
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["collisions"] == 0
    assert m["min_distance"] is None  # no pair: +inf, written as null
    assert (tmp_path / "fleet.png").stat().st_size > 0


def test_merge_times_the_entering_robot_and_spares_the_circulating_ones() -> None:
    sc = load_scenario("fleet-merge", ["sim.dt=0.02", "sim.max_step=0.02", "sim.t_final=70.0"])
    res = run_fleet(sc)
    m = res.metrics
    assert m["collisions"] == 0
    assert m["time_to_spacing"] < 70.0
    # circulating robots: lambda >= 1 - c and the on-cycle rate bound 2 K c mu rho
    c, k, mu, rho = 0.3, 0.5, 0.5, 2.0
    assert m["peak_slowdown_circulating"] <= c * mu * rho + 1e-9
    assert m["peak_deceleration_circulating"] <= 2 * k * c * mu * rho
    heard = res.trajectory.signals["heard"]
    assert np.all(heard[:4] == 1.0)  # the four circulating robots are heard throughout
    assert heard[4, 0] == 0.0  # the entering one joins later
    assert heard[4, -1] == 1.0


def test_the_fleet_figure_labels_every_axis_with_its_unit() -> None:
    from ringnav.viz.fleet import fleet_figure
    from ringnav.viz.layout import unreadable

    sets = ["sim.t_final=1.0", "sim.dt=0.02", "sim.max_step=0.02", "fleet.n=3"]
    result = run_fleet(load_scenario("fleet-splay", sets))
    assert unreadable(fleet_figure(result)) == []
