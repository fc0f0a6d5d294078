"""End to end: the two commands of the sliding-mode page, on short runs."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ringnav.cli import main
from ringnav.drivers.runner import read_timeseries


def test_run_filippov_writes_events(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "f2"
    code = main(
        ["run", "fig2", "--set", "sim.method=filippov", "--set", "sim.t_final=1",
         "--out", str(out), "--no-figures", "--quiet"]
    )  # fmt: skip
    assert code == 0
    lines = (out / "events.csv").read_text("utf-8").splitlines()
    assert lines[0] == "t,kind"
    t, kind = lines[1].split(",")
    assert kind == "enter_sliding"
    assert 0.0 < float(t) < 0.1
    cols = read_timeseries(out / "timeseries.csv")
    assert cols["t"].size == 1001
    assert np.max(np.abs(cols["e1"][cols["t"] > float(t)])) <= 1e-9
    assert (out / "metrics.json").exists()
    assert capsys.readouterr().err == ""


def test_run_implicit_at_10ms(tmp_path: Path) -> None:
    out = tmp_path / "f3"
    code = main(
        ["run", "fig3", "--set", "controller.sign=implicit", "--set", "sim.dt=0.01",
         "--set", "sim.t_final=2", "--out", str(out), "--no-figures", "--quiet"]
    )  # fmt: skip
    assert code == 0
    cols = read_timeseries(out / "timeseries.csv")
    assert cols["t"].size == 201
    assert not (out / "events.csv").exists()
    assert np.max(np.abs(np.diff(cols["v"][100:]))) < 0.05  # no +-2 ks jumps


def test_bad_method_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["run", "fig2", "--set", "sim.method=rk45", "--out", str(tmp_path), "--quiet"])
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert "sim.method" in err
    assert "filippov" in err
    assert "\n" not in err
