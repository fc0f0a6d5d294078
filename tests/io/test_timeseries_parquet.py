"""`ringnav run --format parquet`: timeseries.parquet with its units, read back bit for bit."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from ringnav.cli import main
from ringnav.core.errors import ConfigError
from ringnav.core.jsonio import loads
from ringnav.core.units import unit_of
from ringnav.drivers.runner import run
from ringnav.io.timeseries import (
    find_timeseries,
    parse_formats,
    read_run_timeseries,
    read_timeseries,
    read_timeseries_parquet,
)
from ringnav.scenarios.loader import load_scenario

SETS = ["--set", "sim.t_final=1", "--set", "controller.ks=3"]


def _bits(a: np.ndarray) -> np.ndarray:
    return np.asarray(a, dtype=np.float64).view(np.uint64)


def test_parse_formats() -> None:
    assert parse_formats("csv") == ("csv",)
    assert parse_formats("parquet") == ("parquet",)
    assert parse_formats("parquet, csv") == ("csv", "parquet")
    with pytest.raises(ConfigError, match=r"^--format: must be csv, parquet or both .*'xlsx'"):
        parse_formats("xlsx")


def test_a_bad_format_is_one_line_before_running(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "o"
    assert main(["run", "fig2", "--format", "csv,hdf5", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert err[0].startswith("ringnav: error: --format: must be csv, parquet or both")
    assert "'csv,hdf5'" in err[0]
    assert not out.exists()


def test_parquet_reads_back_bit_for_bit_with_units_and_provenance(tmp_path: Path) -> None:
    pq = pytest.importorskip("pyarrow.parquet")
    from ringnav.io.parquet import field_units, schema_provenance

    argv = ["run", "fig3", *SETS, "--format", "csv,parquet", "--no-figures", "--quiet"]
    assert main([*argv, "--out", str(tmp_path)]) == 0
    lib = run(load_scenario("fig3", ["sim.t_final=1", "controller.ks=3"])).trajectory
    back = read_timeseries_parquet(tmp_path / "timeseries.parquet")
    csv = read_timeseries(tmp_path / "timeseries.csv")
    assert list(back) == list(csv)
    for name, values in back.items():
        assert values.dtype == np.float64
        np.testing.assert_array_equal(_bits(values), _bits(lib.signals[name]))
        np.testing.assert_array_equal(_bits(values), _bits(csv[name]))
    schema = pq.read_schema(tmp_path / "timeseries.parquet")
    assert field_units(schema) == {name: unit_of(name) for name in back}
    sidecar = loads((tmp_path / "timeseries.units.json").read_text("utf-8"))
    assert sidecar == field_units(schema)
    scenario = loads((tmp_path / "scenario.json").read_text("utf-8"))
    assert schema_provenance(schema) == scenario["provenance"]


def test_nan_survives_the_round_trip(tmp_path: Path) -> None:
    pytest.importorskip("pyarrow")
    # a diverging run: its samples after the stop are NaN
    keys = ["sim.t_final=2", "controller.k1=1e9", "sim.dt=0.1", "sim.max_step=0.1"]
    sets = [a for k in keys for a in ("--set", k)]
    argv = ["run", "fig2", *sets, "--format", "parquet", "--no-figures", "--quiet"]
    assert main([*argv, "--out", str(tmp_path)]) == 1
    assert not (tmp_path / "timeseries.csv").exists()
    back = read_run_timeseries(tmp_path)
    lib = run(load_scenario("fig2", keys)).trajectory
    assert np.isnan(back["x"]).any()
    for name, values in back.items():
        np.testing.assert_array_equal(_bits(values), _bits(lib.signals[name]))


def test_a_parquet_only_run_folder_animates(tmp_path: Path) -> None:
    pytest.importorskip("pyarrow")
    argv = ["run", "fig2", "--set", "sim.t_final=1", "--format", "parquet", "--no-figures"]
    assert main([*argv, "--quiet", "--out", str(tmp_path)]) == 0
    assert find_timeseries(tmp_path).name == "timeseries.parquet"
    gif = tmp_path / "a.gif"
    assert main(["animate", str(tmp_path), "--out", str(gif), "--max-frames", "5", "--quiet"]) == 0
    assert gif.stat().st_size > 1000


def test_a_damaged_parquet_file_is_one_line(tmp_path: Path) -> None:
    pytest.importorskip("pyarrow")
    (tmp_path / "timeseries.parquet").write_bytes(b"PAR1 not really")
    with pytest.raises(ConfigError, match=r"^timeseries: .* is not a readable Parquet file"):
        read_run_timeseries(tmp_path)
    with pytest.raises(ConfigError, match=r"has no timeseries\.csv or timeseries\.parquet"):
        find_timeseries(tmp_path / "nothing")


def test_without_pyarrow_parquet_is_refused_before_running(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setitem(sys.modules, "pyarrow", None)  # `import pyarrow` raises ImportError
    out = tmp_path / "o"
    assert main(["run", "fig2", "--format", "parquet", "--out", str(out)]) != 0
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        "ringnav: error: --format: writing timeseries.parquet needs the optional extra: "
        "pip install 'ringnav[sweep]'"
    ]
    assert not out.exists()
