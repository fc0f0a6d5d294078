"""exp6 / exp7: the Section 6 replica end to end (MuJoCo, sensors, estimator, runtime)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from ringnav.cli import main
from ringnav.drivers.runner import read_timeseries, run, write_outputs
from ringnav.metrics import radius_error
from ringnav.reports.reproduce import paper_scenarios
from ringnav.scenarios.loader import load_scenario
from ringnav.scenarios.schema import PAPER_KEYS
from ringnav.sim.trajectory import SIGNALS

pytest.importorskip("mujoco")

SECTION6 = ("exp6", "exp6-matched", "exp7", "exp7-matched")


def test_section6_scenarios_are_paper_scenarios() -> None:
    names = paper_scenarios()
    for name in SECTION6:
        sc = load_scenario(name)
        assert name in names
        assert sc["scenario.figure"].startswith(("Fig. 6", "Fig. 7"))
        assert sc["plant.kind"] == "mujoco"
        assert (sc["controller.k1"], sc["controller.k2"], sc["controller.k3"]) == (2.5, 35.0, 2.5)
        assert sc["controller.ks"] == 0.015
        assert sc["reference.rho"] == 0.69
        assert set(sc.paper) <= set(PAPER_KEYS)
        assert sc.paper
    assert load_scenario("exp6")["reference.mu"] == 1.0
    assert load_scenario("exp6-matched")["reference.mu"] == 0.45
    assert load_scenario("exp7")["reference.kind"] == "circle"


def test_mujoco_robot_reaches_the_ring_with_the_estimator_in_the_loop() -> None:
    res = run(load_scenario("exp6-matched", ["sim.t_final=15"]))
    tr = res.trajectory
    ring = res.ring
    cx, cy = ring.cx, ring.cy
    assert tr.ok
    true_err = radius_error(tr, ring)
    r_hat = np.hypot(tr.signals["x_hat"] - cx, tr.signals["y_hat"] - cy)
    r_true = np.hypot(tr.x - cx, tr.y - cy)
    # Ground truth: on the ring to within 2 cm over the last 3 s ...
    assert float(np.max(true_err[tr.t > 12.0])) < 0.02
    # ... and the estimate the controller used agrees with it to within 2 cm.
    assert float(np.max(np.abs(r_hat - r_true))) < 0.02
    assert res.metrics["est_pos_error_max"] < 0.03
    assert res.metrics["circulation"] == "cw"
    # Section 6's robot is much slower than the kinematic simulations of Section 5.
    assert res.metrics["peak_abs_v"] <= load_scenario("exp6")["runtime.linear_x_max_velocity"]


def test_run_exp7_cli_writes_figures_metrics_and_estimator_plot(tmp_path: Path) -> None:
    out = tmp_path / "exp7"
    assert main(["run", "exp7", "--out", str(out), "--set", "sim.t_final=3", "--quiet"]) == 0
    for name in ("figure.png", "estimation.png", "metrics.json", "timeseries.csv"):
        assert (out / name).is_file(), name
    m = json.loads((out / "metrics.json").read_text())
    assert {"est_pos_error_max", "peak_pos_error_5s", "watchdog_stops"} <= set(m)
    cols = read_timeseries(out / "timeseries.csv")
    header = (out / "timeseries.csv").read_text().splitlines()[0].split(",")
    assert header[: len(SIGNALS)] == list(SIGNALS)
    assert {"x_hat", "est_pos_error", "watchdog"} <= set(header[len(SIGNALS) :])
    assert cols["t"][-1] == pytest.approx(3.0)


def test_csv_of_an_ideal_run_has_only_the_signals(tmp_path: Path) -> None:
    res = run(load_scenario("fig2", ["sim.t_final=0.5"]))
    write_outputs(res, tmp_path, figures=False)
    header = (tmp_path / "timeseries.csv").read_text().splitlines()[0].split(",")
    assert header == list(SIGNALS)


def test_fig8_comparison_and_item8_table(tmp_path: Path) -> None:
    from ringnav.reports.section6 import item8_section, save_fig8

    results = {n: run(load_scenario(n, ["sim.t_final=5"])) for n in SECTION6}
    paths = save_fig8(results, tmp_path)
    assert [p.name for p in paths] == ["fig8-comparison.png", "fig8-comparison-matched.png"]
    assert all(p.stat().st_size > 10_000 for p in paths)
    text = "\n".join(item8_section(results))
    assert "NOTES item 8" in text
    row = next(line for line in text.splitlines() if line.startswith("| peak_abs_v |"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[1] == "0.3"  # the paper's VdP peak speed
    assert math.isclose(float(cells[2]), results["exp6"].metrics["peak_abs_v"], rel_tol=1e-2)


def test_bad_plant_kind_is_one_line_error(capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["run", "exp6", "--out", "unused", "--set", "plant.kind='gazebo'"])
    assert code == 2
    err = capsys.readouterr().err
    assert "plant.kind" in err
    assert len(err.strip().splitlines()) == 1
