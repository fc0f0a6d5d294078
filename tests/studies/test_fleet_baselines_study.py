"""`ringnav study fleet-baselines` writes the per-run table and the summary of docs/FLEET.md."""

from __future__ import annotations

import csv
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from ringnav.cli import main
from ringnav.core.progress import INTERVAL
from ringnav.core.units import unit_of
from ringnav.fleet.baselines import BASELINE_METRIC_KEYS, METHODS
from ringnav.studies import fleet_baselines
from ringnav.studies.fleet_baselines import EPISODE_KEYS, Episode, episodes


def test_the_episodes_are_the_bundled_starts_with_the_filter_the_same_for_all() -> None:
    full = episodes()
    assert {e.scenario for e in full} == {"fleet-splay", "fleet-merge"}
    assert sorted({e.n for e in full if e.scenario == "fleet-splay"}) == [3, 5, 8]
    off = [e for e in full if not e.safety]
    assert all("fleet.safety=false" in e.sets for e in off)
    assert len(off) == 2
    quick = episodes(quick=True)
    assert all("sim.t_final=20" in e.sets for e in quick)


def test_every_column_has_a_unit() -> None:
    for name in (*EPISODE_KEYS, *BASELINE_METRIC_KEYS):
        unit_of(name)


def test_the_study_command_writes_both_tables(
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    tables_described: Callable[..., Any],
) -> None:
    tiny = [Episode("fleet-splay", 2, 0, True, ("fleet.n=2", "sim.t_final=1"))]
    monkeypatch.setattr(fleet_baselines, "episodes", lambda quick=False: tiny)
    monkeypatch.setenv(INTERVAL, "0")  # a progress line at every step
    out = tmp_path / "fb"
    assert main(["study", "fleet-baselines", "--out", str(out), "--quick"]) == 0
    with (out / "baselines.csv").open(encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["method"] for r in rows] == list(METHODS)
    assert all(r["collisions"] == "0" and float(r["min_distance"]) > 0.3 for r in rows)
    md = (out / "baselines.md").read_text("utf-8")
    assert "`ringnav study fleet-baselines --quick --out OUT`" in md
    assert md.count("| fleet-splay | on |") == len(METHODS)
    captured = capsys.readouterr()
    assert "wrote 4 files" in captured.out  # baselines.csv, its units, baselines.md, study.json
    n = len(METHODS)
    lines = [ln.split(" runs")[0] for ln in captured.err.splitlines() if ln.startswith("fleet-")]
    assert lines == [f"fleet-baselines:   0% 0/{n}", f"fleet-baselines: 100% {n}/{n}"]
    record = tables_described(out, "fleet-baselines", ["baselines.csv"])
    assert list(record["provenance"]["scenario_sha256"]) == ["fleet-splay fleet.n=2 sim.t_final=1"]


def test_merge_slowdowns_say_whom_each_method_slows() -> None:
    rows = fleet_baselines.merge_slowdowns(t_final=3.0)
    assert [(r["safety"], r["method"]) for r in rows] == [
        (1, "ours"), (1, "circle-splay"), (0, "ours"), (0, "circle-splay"),
    ]  # fmt: skip
    by = {(r["safety"], r["method"]): r["peak_slowdown"] for r in rows}
    # the preassigned pattern is turned to fit the entering robot: the four on the ring brake
    assert np.all(by[(0, "circle-splay")][:4] > 0.5)
    # ours leaves the circulating references in place
    assert np.all(by[(0, "ours")][:4] < 0.01)
    assert by[(0, "ours")][4] == 0.0  # the entering robot is not on the ring yet
