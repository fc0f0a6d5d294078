"""``ringnav reproduce``: the sweep's progress (lines in a log, none with --quiet), and the
units of its phase-scan table."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from ringnav.cli import main
from ringnav.core.progress import INTERVAL
from ringnav.core.units import UNITS
from ringnav.reports import reproduce as reproduce_module

SHORT = ["--set", "sim.t_final=0.5"]


@pytest.fixture
def two_scenarios(monkeypatch: pytest.MonkeyPatch) -> None:
    """Reproduce only fig1 (the oscillator alone) and fig4 (the circle, with its phase scan)."""
    monkeypatch.setattr(reproduce_module, "paper_scenarios", lambda: ["fig1", "fig4"])


@pytest.mark.usefixtures("two_scenarios")
def test_reproduce_progress_in_a_log_counts_scenarios(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setenv(INTERVAL, "0")
    out = tmp_path / "rep"
    assert main(["reproduce", "--out", str(out), *SHORT]) == 0
    captured = capsys.readouterr()
    assert "\r" not in captured.out + captured.err
    lines = [ln for ln in captured.err.splitlines() if ln.startswith("reproduce:")]
    assert [ln.split(" scenarios")[0] for ln in lines] == [
        "reproduce:   0% 0/2",
        "reproduce:  50% 1/2",
        "reproduce: 100% 2/2",
    ]
    assert "[2/2] fig4: ok" in captured.out
    # the phase scan's table has its units sidecar, every column in order
    scan = out / "fig4-scan"
    with (scan / "phase_scan.csv").open(encoding="utf-8") as fh:
        header = next(csv.reader(fh))
    units = json.loads((scan / "phase_scan.units.json").read_text("utf-8"))
    assert list(units) == header == ["phase", "direction", "peak_abs_v", "peak_abs_omega"]
    assert units == {name: UNITS[name] for name in header}
    assert units["phase"] == "rad"
    summary = json.loads((out / "summary.json").read_text("utf-8"))
    assert set(summary["provenance"]["scenario_sha256"]) == {"fig1", "fig4"}


@pytest.mark.usefixtures("two_scenarios")
def test_reproduce_quiet_prints_no_progress(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setenv(INTERVAL, "0")
    assert main(["reproduce", "--out", str(tmp_path / "rep"), *SHORT, "--quiet"]) == 0
    assert capsys.readouterr() == ("", "")
    assert (tmp_path / "rep" / "report.md").is_file()
