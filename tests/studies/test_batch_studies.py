"""The bundled batch studies run end to end (quick versions) and say sensible things."""

from __future__ import annotations

import csv
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from ringnav.batch import simulate_batch
from ringnav.cli import main
from ringnav.core.progress import INTERVAL
from ringnav.core.provenance import scenario_hash
from ringnav.io.timeseries import units_path
from ringnav.scenarios.batch_runs import BatchRun, simulate_packed
from ringnav.scenarios.engines import BATCH
from ringnav.scenarios.loader import load_scenario
from ringnav.scenarios.pack import pack
from ringnav.studies import batches
from ringnav.studies.disturbance_bound import implied_bounds
from ringnav.studies.entry_map import entry_map

#: ``tables_described(out, study, tables)`` of tests/studies/conftest.py.
TableCheck = Callable[..., Any]


@pytest.mark.parametrize(
    ("name", "files"),
    [
        (
            "entry-map",
            [
                "entry_map.csv",
                "entry_map_toward-centre.png",
                "entry_map_along-ring.png",
                "entry_map_failures.png",
            ],
        ),
        ("gains", ["gains.csv", "gains.png"]),
    ],
)
def test_study_writes_data_and_figures(
    name: str,
    files: list[str],
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    tables_described: TableCheck,
) -> None:
    monkeypatch.setenv(INTERVAL, "0")  # a progress line at every step, but for --quiet
    out = tmp_path / name
    assert main(["study", name, "--out", str(out), "--quick", "--quiet"]) == 0
    assert capsys.readouterr() == ("", "")
    for f in files:
        assert (out / f).stat().st_size > 0, f
    tables = [p for p in files if p.endswith(".csv")]
    with (out / tables[0]).open() as fh:
        rows = list(csv.DictReader(fh))
    assert rows
    assert {"peak_abs_v", "status", "time_to_ring"} <= set(rows[0])
    record = tables_described(out, name, tables)
    assert record["options"]["quick"] is True


def test_disturbance_bound_gives_each_amplitude_its_unit(
    tmp_path: Path, tables_described: TableCheck
) -> None:
    """D bounds both channels: it is written as d1 (m/s) and d2 (rad/s), not one column."""
    out = tmp_path / "bound"
    assert main(["study", "disturbance-bound", "--out", str(out), "--quick", "--quiet"]) == 0
    assert (out / "disturbance_bound.png").stat().st_size > 0
    tables = ["disturbance_bound.csv", "disturbance_bound_implied.csv"]
    tables_described(out, "disturbance-bound", tables)
    for name in tables:
        units = json.loads(units_path(out / name).read_text())
        assert "D" not in units
        assert units["disturbance.d1_amplitude"] == "m/s"
        assert units["disturbance.d2_amplitude"] == "rad/s"
        with (out / name).open() as fh:
            rows = list(csv.DictReader(fh))
        assert all(r["disturbance.d1_amplitude"] == r["disturbance.d2_amplitude"] for r in rows)


def test_study_progress_in_a_log_counts_runs(
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    tables_described: TableCheck,
) -> None:
    """``ringnav study`` shows the sweep's progress: plain lines in a log, no bar."""
    monkeypatch.setenv(INTERVAL, "0")
    out = tmp_path / "gains"
    assert main(["study", "gains", "--out", str(out), "--quick"]) == 0
    err = capsys.readouterr().err
    assert "\r" not in err
    lines = [ln.split(" runs")[0] for ln in err.splitlines() if ln.startswith("gains:")]
    assert lines[0] == "gains:   0% 0/20"  # 4 gains x 5 factors
    assert lines[-1] == "gains: 100% 20/20"
    assert len(lines) > 2
    record = tables_described(out, "gains", ["gains.csv"])
    base = load_scenario("fig3", ["sim.t_final=6.0"])
    assert record["provenance"]["scenario_sha256"] == {"fig3": scenario_hash(base.values)}
    assert record["options"]["backend"] in ("numba", "numpy")  # the kernel that ran


def test_a_batch_in_chunks_is_the_batch_in_one_call() -> None:
    sc = load_scenario("fig3", ["sim.t_final=0.5"])
    n = 7
    cols = {
        "disturbance.kind": np.array(["sinusoid", "random"] * 3 + ["none"], dtype=object),
        "disturbance.d1_amplitude": np.linspace(0.0, 1.0, n),
        "disturbance.seed": np.arange(n, dtype=float),
        "robot.x0": np.linspace(-2.0, 2.0, n),
    }
    seen: list[tuple[int, int]] = []
    chunked = simulate_packed(
        sc, cols, n, backend="numpy", chunks=3, progress=lambda d, t: seen.append((d, t))
    )
    whole = simulate_batch(pack(sc, cols), backend="numpy")
    assert seen == [(0, 7), (3, 7), (6, 7), (7, 7)]
    np.testing.assert_array_equal(chunked.metrics, whole.metrics)
    np.testing.assert_array_equal(chunked.final, whole.final)
    assert list(chunked.status) == list(whole.status)
    assert chunked.errors == whole.errors


def test_a_study_runs_its_batch_on_the_engine_table(monkeypatch: pytest.MonkeyPatch) -> None:
    """The studies' batches go through the base's entry (its batch run), which returns
    the packed batch's numbers, final states and the kernel that ran."""
    sc = load_scenario("fig3", ["sim.t_final=0.5"])
    cols = {"robot.x0": np.linspace(-1.0, 1.0, 3), "disturbance.kind": ["none"] * 3}
    looked_up: list[Any] = []
    original = batches.batch_runner
    monkeypatch.setattr(batches, "batch_runner", lambda e: looked_up.append(e) or original(e))
    seen: list[tuple[int, int]] = []
    res = batches.run_members(sc, cols, backend="numpy", progress=lambda d, t: seen.append((d, t)))
    whole = simulate_batch(pack(sc, cols), backend="numpy")
    assert looked_up == [BATCH]
    assert isinstance(res, BatchRun)
    assert res.backend == whole.backend == "numpy"
    assert seen[0] == (0, 3)
    assert seen[-1] == (3, 3)
    np.testing.assert_array_equal(res.final, whole.final)
    np.testing.assert_array_equal(res.column("peak_abs_v"), whole.column("peak_abs_v"))
    assert list(res.status) == list(whole.status)
    assert set(res.columns) == set(whole.table())  # a study's table: no error column


def test_entry_map_masks_the_centre_and_matches_heading_geometry() -> None:
    data = entry_map(n=5, t_final=2.0, backend="numpy")
    masked = data["masked"]
    assert masked.shape == (5, 5)
    assert masked[2, 2]
    assert int(masked.sum()) == 1
    for ref in ("vdp", "circle"):
        for h in ("toward-centre", "along-ring"):
            assert data["status"][ref][h][2, 2] == "masked"
            assert np.isnan(data["metrics"][ref][h]["peak_abs_v"][2, 2])
    # The VdP reference starts at the robot: no initial position error.
    cols = data["columns"]
    assert np.array_equal(cols["reference.x0"], cols["robot.x0"])


def test_unknown_study_exits_2(tmp_path: Path) -> None:
    with pytest.raises(SystemExit) as info:
        main(["study", "nope", "--out", str(tmp_path)])
    assert info.value.code == 2


def test_implied_bound_vanishes_without_disturbance_and_grows() -> None:
    D = np.array([0.0, 0.5, 1.0, 3.0])
    e1, s3 = implied_bounds(D, 0.8, 2.0, 12.5, 2.5)
    assert e1[0] == 0.0
    assert s3[0] == 0.0
    assert np.all(np.diff(e1) > 0)
    assert np.all(np.diff(s3) > 0)
    # With ks > D the sin(e3) bound is D / k3 (completing the square in (32)).
    assert s3[1] == pytest.approx(0.5 / 12.5)
