"""The CLI end to end, in a subprocess like a user would run it."""

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ringnav.cli import main
from ringnav.drivers.runner import read_timeseries, run
from ringnav.scenarios import load_scenario
from ringnav.sim import SIGNALS

METRIC_KEYS = {
    "peak_abs_v",
    "peak_abs_omega",
    "peak_abs_e1",
    "peak_abs_e2",
    "peak_abs_e3",
    "peak_pos_error",
    "iae_pos_5s",
    "iae_e3_5s",
    "final_abs_e1",
    "final_abs_e2",
    "final_abs_e3",
    "final_radius_error",
    "time_to_ring",
    "circulation",
    "status",
}


def _ringnav(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "ringnav", *args], capture_output=True, text=True, check=False
    )


def test_run_writes_timeseries_metrics_and_figures(tmp_path: Path) -> None:
    out = tmp_path / "run"
    sets = ["--set", "sim.t_final=1.5", "--set", "controller.ks=3"]
    proc = _ringnav("run", "fig3", *sets, "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    cols = read_timeseries(out / "timeseries.csv")
    assert list(cols) == list(SIGNALS)
    assert cols["t"].size == 1501
    # the CSV reads back exactly what the library computes
    lib = run(load_scenario("fig3", ["sim.t_final=1.5", "controller.ks=3"])).trajectory
    for name in SIGNALS:
        np.testing.assert_array_equal(cols[name], lib.signals[name])
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics.keys() >= METRIC_KEYS
    assert metrics["status"] == "ok"
    for png in ("figure", "trajectory", "errors", "inputs", "orientation", "angular_velocity"):
        assert (out / f"{png}.png").stat().st_size > 10_000
    scen = json.loads((out / "scenario.json").read_text())
    assert scen["controller.ks"] == 3.0


def test_portrait_run(tmp_path: Path) -> None:
    assert main(["run", "fig1", "--out", str(tmp_path), "--quiet"]) == 0
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["circulation"] == "cw"
    assert m["period"] == pytest.approx(2 * np.pi, rel=1e-3)
    assert (tmp_path / "portrait.png").exists()


def test_user_toml_file(tmp_path: Path) -> None:
    f = tmp_path / "mine.toml"
    f.write_text('[scenario]\nbase = "fig2"\n[reference]\ndirection = "ccw"\n[sim]\nt_final = 12\n')
    assert main(["run", str(f), "--out", str(tmp_path / "o"), "--no-figures", "--quiet"]) == 0
    m = json.loads((tmp_path / "o" / "metrics.json").read_text())
    assert m["circulation"] == "ccw"
    assert m["final_radius_error"] < 1e-2


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["run", "fig2", "--set", "reference.rho=-1"], "reference.rho: must be > 0, got -1.0"),
        (["run", "fig2", "--set", "robot.wheels=2"], "robot.wheels: unknown key"),
        (["run", "fig2", "--set", "controller.k1=fast"], "controller.k1: must be a number"),
        (
            ["run", "fig2", "--set", "reference.x0=0", "--set", "reference.y0=0"],
            "unstable equilibrium",
        ),
        (["run", "fig9"], "unknown scenario 'fig9'; bundled scenarios are "),
        # a model refuses its bare field; the CLI names the scenario key
        (["run", "fig2", "--set", "controller.k1=-1"], "controller.k1: must be > 0, got -1.0"),
        (
            ["run", "fig2", "--set", "sim.dt=0.3"],
            "sim.t_final: must be a whole number of control periods sim.dt = 0.3, got 20.0",
        ),
        (["run", "exp6", "--set", "plant.friction=0"], "plant.friction: must be > 0, got 0.0"),
        (["run", "exp6", "--set", "sensors.encoder_cpr=0"], "sensors.encoder_cpr: must be > 0"),
        (
            ["run", "exp6", "--set", "estimator.max_gyro_gap=0"],
            "estimator.max_gyro_gap: must be > 0, got 0.0",
        ),
    ],
)
def test_bad_input_is_one_line_exit_2_no_traceback(
    tmp_path: Path, args: list[str], needle: str
) -> None:
    if "exp6" in args:  # without MuJoCo the missing extra is named first (exit 3)
        pytest.importorskip("mujoco")
    proc = _ringnav(*args, "--out", str(tmp_path))
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith("ringnav: error: ")
    assert needle in lines[0]


def test_scenarios_lists_each_with_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["scenarios"]) == 0
    out = capsys.readouterr().out.strip().splitlines()
    names = [line.split()[0] for line in out]
    assert {"fig1", "fig2", "fig3", "fig4", "fig4-fair"} <= set(names)
    assert main(["scenarios", "--keys"]) == 0
    assert "controller.ks" in capsys.readouterr().out


def test_reproduce_smoke_writes_every_scenario_and_report(tmp_path: Path) -> None:
    out = tmp_path / "rep"
    assert main(["reproduce", "--out", str(out), "--set", "sim.t_final=1", "--quiet"]) == 0
    report = (out / "report.md").read_text()
    for name in ("fig1", "fig2", "fig3", "fig4", "fig4-fair"):
        assert (out / name / "metrics.json").exists()
        assert f"`{name}`" in report
    assert "--set sim.t_final=1" in report
    assert "| peak_abs_omega | 6 |" in report
    assert (out / "fig4-scan" / "phase_scan.png").exists()
    assert (out / "comparison.png").exists()
    assert "Errata checks" in report
    experiment = ("exp6", "exp6-matched", "exp7", "exp7-matched")
    if importlib.util.find_spec("mujoco") is not None:
        assert all((out / name / "metrics.json").exists() for name in experiment)
        assert (out / "fig8-comparison.png").exists()
        assert "Incomplete run" not in report
    else:  # the core-only install: the Section 6 replica is skipped, and the report says so
        assert not any((out / name).exists() for name in experiment)
        assert f"- {', '.join(experiment)}: plant.kind: 'mujoco' needs" in report
