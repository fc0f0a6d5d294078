"""Every JSON file the command line writes is strict JSON with its units and provenance.

The commands below write every kind of JSON ringnav makes: a run's
``metrics.json``, ``scenario.json`` and units sidecars (a diverged run, whose
metrics are ``null``; a Filippov run with events), the reproduction's
``summary.json``, a sweep's ``spec.json`` and the benchmark's ``setup.json``.
Each is parsed with ``parse_constant`` refusing ``NaN`` and ``Infinity``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from ringnav.cli import main
from ringnav.core.jsonio import loads
from ringnav.core.provenance import provenance, scenario_hash
from ringnav.core.units import unit_of
from ringnav.scenarios.loader import load_scenario

DIVERGE = ["sim.t_final=2", "controller.k1=1e9", "sim.dt=0.1", "sim.max_step=0.1"]


def _sets(keys: list[str]) -> list[str]:
    return [a for k in keys for a in ("--set", k)]


def strict_load(path: Path) -> Any:
    def refuse(name: str) -> Any:
        pytest.fail(f"{path} holds {name}: not strict JSON")

    return json.loads(path.read_text("utf-8"), parse_constant=refuse)


def every_json(root: Path) -> dict[str, Any]:
    """Every ``*.json`` under ``root`` (relative path -> parsed), strictly parsed."""
    found = {str(p.relative_to(root)): strict_load(p) for p in sorted(root.rglob("*.json"))}
    assert found, f"no JSON under {root}"
    return found


def _versions(record: dict[str, Any]) -> None:
    want = provenance()
    assert {k: record[k] for k in want} == want


def test_a_run_writes_strict_json_with_units_and_provenance(tmp_path: Path) -> None:
    out = tmp_path / "diverged"
    argv = ["run", "fig2", *_sets(DIVERGE), "--no-figures", "--quiet", "--out", str(out)]
    assert main(argv) == 1  # diverged: its metrics are null, never NaN
    files = every_json(out)
    assert set(files) == {"metrics.json", "scenario.json", "timeseries.units.json"}
    metrics = files["metrics.json"]
    assert metrics["status"] == "diverged"
    assert metrics["peak_abs_v"] is None
    described = {k: v for k, v in metrics.items() if k not in ("units", "provenance")}
    assert metrics["units"] == {k: unit_of(k) for k in described}
    sc = load_scenario("fig2", DIVERGE)
    assert metrics["provenance"]["scenario_sha256"] == scenario_hash(sc.values)
    _versions(metrics["provenance"])
    assert files["scenario.json"]["provenance"] == metrics["provenance"]
    header = (out / "timeseries.csv").read_text("utf-8").splitlines()[0].split(",")
    assert list(files["timeseries.units.json"]) == header


def test_a_filippov_run_describes_its_events(tmp_path: Path) -> None:
    keys = ["sim.method=filippov", "sim.t_final=1"]
    argv = ["run", "fig2", *_sets(keys), "--no-figures", "--quiet"]
    assert main([*argv, "--out", str(tmp_path)]) == 0
    files = every_json(tmp_path)
    assert files["events.units.json"] == {"t": "s", "kind": ""}
    assert (tmp_path / "events.csv").read_text("utf-8").startswith("t,kind\n")


def test_the_bag_metadata_holds_the_provenance(tmp_path: Path) -> None:
    pytest.importorskip("rosbags")
    yaml = pytest.importorskip("ruamel.yaml")
    bag = tmp_path / "bag"
    argv = ["run", "fig2", "--set", "sim.t_final=0.5", "--no-figures", "--quiet"]
    assert main([*argv, "--out", str(tmp_path / "run"), "--bag", str(bag)]) == 0
    meta = yaml.YAML(typ="safe").load((bag / "metadata.yaml").read_text("utf-8"))
    custom = meta["rosbag2_bagfile_information"]["custom_data"]
    parsed = {k: loads(custom[k]) for k in ("ringnav.params", "ringnav.sources")}
    assert parsed["ringnav.params"]["reference.rho"] == 2.0
    record = loads(custom["ringnav.core.provenance"])
    run_record = strict_load(tmp_path / "run" / "scenario.json")["provenance"]
    assert record == run_record


@pytest.mark.slow
def test_reproduce_writes_strict_json_and_reports_its_provenance(tmp_path: Path) -> None:
    out = tmp_path / "rep"
    code = main(["reproduce", "--out", str(out), "--set", "sim.t_final=1", "--quiet"])
    assert code in (0, 1)
    files = every_json(out)
    summary = files["summary.json"]
    names = [n for n in summary if n not in ("units", "provenance")]
    assert {"fig1", "fig2", "fig3"} <= set(names)
    assert any(v is None for n in names for v in summary[n].values())  # a NaN became null
    hashes = summary["provenance"]["scenario_sha256"]
    assert set(hashes) == set(names)
    for name in names:
        assert files[f"{name}/metrics.json"]["provenance"]["scenario_sha256"] == hashes[name]
        assert set(summary[name]) <= set(summary["units"])
    report = (out / "report.md").read_text("utf-8")
    assert "## Provenance" in report
    assert f"| fig2 | `{hashes['fig2']}` |" in report
    assert f"numpy {summary['provenance']['numpy']}" in report


def test_a_sweep_labels_its_tables_and_grid(tmp_path: Path) -> None:
    pq = pytest.importorskip("pyarrow.parquet")
    xr = pytest.importorskip("xarray")
    from ringnav.io.parquet import field_units, schema_provenance

    spec = tmp_path / "spec.toml"
    spec.write_text(
        '[sweep]\nbase = "fig2"\nset = ["sim.t_final=1"]\nchunk_size = 2\n'
        '[grid]\n"robot.x0" = {values = [-3.1, -2.5]}\n'
        '"controller.sign" = {values = ["explicit", "implicit"]}\n',
        "utf-8",
    )
    out = tmp_path / "out"
    assert main(["sweep", str(spec), "--out", str(out), "--quiet", "--backend", "numpy"]) == 0
    files = every_json(out)
    record = files["spec.json"]["provenance"]
    base = load_scenario("fig2", ["sim.t_final=1"])
    assert record["scenario_sha256"] == scenario_hash(base.values)
    _versions(record)
    for table in (out / "results.parquet", *sorted((out / "chunks").glob("*.parquet"))):
        schema = pq.read_schema(table)
        assert field_units(schema) == {f.name: unit_of(f.name) for f in schema}, table
    assert schema_provenance(pq.read_schema(out / "results.parquet")) == record
    with xr.open_dataset(out / "results.nc", engine="h5netcdf") as ds:
        assert ds["peak_abs_v"].attrs["units"] == "m/s"
        assert ds["robot.x0"].attrs["units"] == "m"
        assert "units" not in ds["status"].attrs  # text
        assert "units" not in ds["controller.sign"].attrs
        assert ds.attrs["scenario_sha256"] == record["scenario_sha256"]
        assert ds.attrs["ringnav_version"] == record["ringnav"]
        assert ds.attrs["numpy_version"] == record["numpy"]


def test_the_benchmark_setup_is_strict_json_with_provenance(tmp_path: Path) -> None:
    from ringnav.benchmark import BenchmarkConfig, benchmark, method_named
    from ringnav.benchmark.starts import StartSet
    from ringnav.references.ring import Ring

    starts = StartSet(ring=Ring(rho=2.0), n_directions=1, distances=(1.2,), headings=("toward",))
    benchmark(
        tmp_path,
        starts=starts,
        config=BenchmarkConfig(t_final=1.0, dt=4e-3),
        methods=[method_named("gvf")],
        figures=False,
    )
    files = every_json(tmp_path)
    _versions(files["setup.json"]["provenance"])
