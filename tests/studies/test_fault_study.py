"""The fault study and the Faults record."""

from __future__ import annotations

import csv
import json
import math
import sys
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st
from matplotlib.figure import Figure

from ringnav.cli import main
from ringnav.core.errors import ConfigError
from ringnav.core.faults import Faults, dead_zone
from ringnav.scenarios.loader import load_scenario
from ringnav.studies import faults as study
from ringnav.viz.layout import unreadable


@given(p=st.floats(-2, 2, allow_nan=False))
def test_dropout_must_be_a_probability(p: float) -> None:
    if 0 <= p < 1:
        assert Faults(encoder_dropout=p).encoder_dropout == p
    else:
        with pytest.raises(ConfigError, match=r"^encoder_dropout: "):
            Faults(encoder_dropout=p)


def test_fault_windows_and_dead_zone() -> None:
    f = Faults(stall_wheel="left", stall_start=1.0, stall_duration=0.5, slip_friction=0.2)
    assert f.stalled(0.99) == "none"
    assert f.stalled(1.2) == "left"
    assert f.stalled(1.5) == "none"
    assert not f.slipping(1.0)  # no window
    assert dead_zone(0.4, 0.5) == 0.0
    assert dead_zone(-0.6, 0.5) == -0.6
    assert Faults().any is False
    assert f.any


def test_slip_needs_physics() -> None:
    from ringnav.drivers.runner import run

    sc = load_scenario("exp6", ["plant.kind='kinematic'", "faults.slip_friction=0.5"])
    with pytest.raises(ConfigError, match=r"faults\.slip_friction"):
        run(sc)


def test_study_reports_hold_and_watchdog(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    pytest.importorskip("mujoco")
    import ringnav.viz.faults as viz

    figures: list[Figure] = []
    save = viz.save_figure

    def keep(fig: Figure, path: Path, **kw: Any) -> None:
        figures.append(fig)
        save(fig, path, **kw)

    monkeypatch.setattr(viz, "save_figure", keep)
    cases = [
        study.FaultCase("none", 0.0, "", {}),
        study.FaultCase(
            "blackout", 2.0, "s", {"faults.blackout_start": 5.0, "faults.blackout_duration": 2.0}
        ),
    ]
    rows = study.run_fault_study(
        load_scenario("exp6-matched"), cases=cases, t_final=10.0, log=lambda s: None
    )
    clean, dark = rows
    assert clean.holds_ring
    assert clean.watchdog_stops == 0
    assert math.isnan(clean.first_stop)
    assert dark.watchdog_stops == 1
    assert dark.first_stop == pytest.approx(5.5, abs=0.03)
    assert 0.0 < dark.stopped_within < 1.0
    assert dark.watchdog_time == pytest.approx(1.5, abs=0.05)
    paths = study.write_fault_study(rows, tmp_path)
    assert {p.name for p in paths} == {
        "faults.csv", "faults.units.json", "faults.md", "study.json", "faults.png", "watchdog.png",
    }  # fmt: skip
    with (tmp_path / "faults.csv").open(encoding="utf-8") as fh:
        written = list(csv.DictReader(fh))
    units = json.loads((tmp_path / "faults.units.json").read_text("utf-8"))
    assert list(units) == list(written[0])  # every column, in order
    assert units["severity"] == "{severity_unit}"  # a mixed-unit column names its unit column
    assert [(r["fault"], r["severity"], r["severity_unit"]) for r in written] == [
        ("none", "0.0", "1"),
        ("blackout", "2.0", "s"),
    ]
    assert [r["holds_ring"] for r in written] == ["1", str(int(dark.holds_ring))]
    record = json.loads((tmp_path / "study.json").read_text("utf-8"))
    assert record["study"] == "faults"
    assert set(record["provenance"]["scenario_sha256"]) == {"none", "blackout 2"}
    table = (tmp_path / "faults.md").read_text()
    assert "| blackout | 2 s |" in table
    assert len(figures) == 2
    for fig in figures:  # labelled in SI units, legends off the data
        assert unreadable(fig) == [], fig.get_suptitle()


def test_cli_study_faults(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    pytest.importorskip("mujoco")
    monkeypatch.setattr(
        study,
        "default_cases",
        lambda: [
            study.FaultCase("none", 0.0, "", {}),
            study.FaultCase("latency", 0.05, "s", {"faults.latency": 0.05}),
        ],
    )
    code = main(
        [
            "study",
            "faults",
            "--out",
            str(tmp_path),
            "--base",
            "exp6-matched",
            "--t-final",
            "3",
            "--quiet",
        ]
    )
    assert code == 0
    assert (tmp_path / "faults.csv").read_text().count("\n") == 3


def test_cli_study_faults_refusals(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """Without a robot: bad input (2); without MuJoCo: the missing extra (3); nothing written."""
    assert main(["study", "faults", "--out", str(tmp_path / "a"), "--base", "fig2"]) == 2
    assert "--base: 'fig2' has plant.kind = 'ideal'" in capsys.readouterr().err
    monkeypatch.setitem(sys.modules, "mujoco", None)  # as if ringnav[physics] were missing
    assert main(["study", "faults", "--out", str(tmp_path / "b"), "--quick"]) == 3
    err = capsys.readouterr().err.strip().splitlines()
    extra = "needs the optional extra: pip install 'ringnav[physics]'"
    assert err == [f"ringnav: error: plant.kind: 'mujoco' {extra}"]
    assert not (tmp_path / "b").exists()
