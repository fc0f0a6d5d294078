"""Sweeps: chunked, resumable, replayable, and the same on a Dask cluster."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pyarrow")
import pyarrow.parquet as pq

from ringnav.cli import main
from ringnav.core.errors import ConfigError
from ringnav.sweep import execute
from ringnav.sweep.execute import chunk_path, run_sweep
from ringnav.sweep.spec import load_spec

GRID = """
[sweep]
base = "fig2"
set = ["sim.t_final=1.5"]
seed = 11
chunk_size = 3

[sweep.link]
"reference.x0" = "robot.x0"

[grid]
"robot.x0" = {start = -2, stop = 2, num = 4}
"controller.sign" = {values = ["explicit", "implicit"]}
"""

RANDOM = """
[sweep]
base = "fig3"
set = ["sim.t_final=1", "disturbance.kind=random", "disturbance.d1_amplitude=0.2"]
chunk_size = 4
seed = 3

[random]
n = 10
"robot.theta0" = {dist = "uniform", low = -3, high = 3}
"controller.ks" = {dist = "loguniform", low = 0.5, high = 2}
"controller.sign" = {dist = "choice", values = ["explicit", "saturation"]}
"""


def _spec(tmp_path: Path, text: str, name: str = "spec.toml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def _table(path: Path) -> dict[str, list[object]]:
    return pq.read_table(path).to_pydict()


def test_grid_sweep_writes_parquet_and_netcdf(tmp_path: Path) -> None:
    spec = load_spec(_spec(tmp_path, GRID))
    path = run_sweep(spec, tmp_path / "out", progress=None, log=lambda s: None)
    rows = _table(path)
    assert rows["run"] == list(range(8))
    assert rows["robot.x0"] == rows["reference.x0"]
    assert rows["controller.sign"][:2] == ["explicit", "implicit"]
    assert set(rows["status"]) == {"ok"}
    assert len(list((tmp_path / "out" / "chunks").glob("*.parquet"))) == 3
    xr = pytest.importorskip("xarray")
    ds = xr.open_dataset(tmp_path / "out" / "results.nc", engine="h5netcdf")
    try:
        assert ds["peak_abs_v"].shape == (4, 2)
        np.testing.assert_array_equal(ds["peak_abs_v"].values.ravel(), np.array(rows["peak_abs_v"]))
    finally:
        ds.close()


def test_row_replays_with_ringnav_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    spec_path = _spec(tmp_path, RANDOM)
    out = tmp_path / "out"
    assert main(["sweep", str(spec_path), "--out", str(out), "--quiet"]) == 0
    rows = _table(out / "results.parquet")
    row = 6
    assert main(["sweep", str(spec_path), "--out", str(out), "--replay", str(row)]) == 0
    command = capsys.readouterr().out.strip().split()
    assert command[:2] == ["ringnav", "run"]
    assert main([*command[1:], "--no-figures", "--quiet"]) == 0
    replay_dir = Path(command[command.index("--out") + 1])
    metrics = json.loads((replay_dir / "metrics.json").read_text())
    del metrics["units"], metrics["provenance"]  # what describes the metrics
    for key, value in metrics.items():
        got = rows[key][row]
        if isinstance(value, str):
            assert got == value
        elif value is None:
            assert got is None or math.isnan(got)
        else:
            assert abs(got - value) <= 1e-12, key


def test_rerun_skips_finished_chunks_and_interrupt_keeps_them(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    spec = load_spec(_spec(tmp_path, RANDOM))
    fresh = _table(run_sweep(spec, tmp_path / "fresh", progress=None, log=lambda s: None))
    out = tmp_path / "out"
    real = execute.write_chunk
    calls = {"n": 0}

    def flaky(columns: dict[str, object], path: Path) -> None:
        calls["n"] += 1
        if calls["n"] == 2:
            raise KeyboardInterrupt
        real(columns, path)  # type: ignore[arg-type]

    monkeypatch.setattr(execute, "write_chunk", flaky)
    with pytest.raises(KeyboardInterrupt):
        run_sweep(spec, out, progress=None, log=lambda s: None)
    assert chunk_path(out, 0).exists()
    assert not chunk_path(out, 1).exists()
    monkeypatch.setattr(execute, "write_chunk", real)
    ran: list[int] = []
    original = execute.run_chunk

    def counting(spec_, c, *a, **k):  # type: ignore[no-untyped-def]
        ran.append(c)
        return original(spec_, c, *a, **k)

    monkeypatch.setattr(execute, "run_chunk", counting)
    resumed = _table(run_sweep(spec, out, progress=None, log=lambda s: None))
    assert 0 not in ran
    assert sorted(ran) == list(range(1, spec.n_chunks))
    assert resumed == fresh or _same(resumed, fresh)


def _same(a: dict[str, list[object]], b: dict[str, list[object]]) -> bool:
    for k in a:
        for x, y in zip(a[k], b[k], strict=True):
            if isinstance(x, float) and math.isnan(x):
                if not (isinstance(y, float) and math.isnan(y)):
                    return False
            elif x != y:
                return False
    return True


def test_changed_spec_in_same_folder_is_refused(tmp_path: Path) -> None:
    spec = load_spec(_spec(tmp_path, GRID))
    run_sweep(spec, tmp_path / "out", progress=None, log=lambda s: None)
    other = load_spec(_spec(tmp_path, GRID.replace("seed = 11", "seed = 12"), "b.toml"))
    with pytest.raises(ConfigError, match="different sweep"):
        run_sweep(other, tmp_path / "out", progress=None, log=lambda s: None)


def test_distributed_equals_in_process(tmp_path: Path) -> None:
    distributed = pytest.importorskip("distributed")
    spec = load_spec(_spec(tmp_path, RANDOM))
    local = _table(run_sweep(spec, tmp_path / "local", progress=None, log=lambda s: None))
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        remote = _table(
            run_sweep(spec, tmp_path / "dask", client=client, progress=None, log=lambda s: None)
        )
    assert _same(local, remote)


@pytest.mark.serial  # a Dask scheduler and two worker processes on loopback ports
def test_local_cluster_of_processes_equals_in_process(tmp_path: Path) -> None:
    pytest.importorskip("distributed")
    spec = load_spec(_spec(tmp_path, GRID))
    local = _table(run_sweep(spec, tmp_path / "local", progress=None, log=lambda s: None))
    procs = _table(
        run_sweep(spec, tmp_path / "procs", workers=2, progress=None, log=lambda s: None)
    )
    assert _same(local, procs)


@pytest.mark.serial  # the port it frees must stay free
def test_a_dead_scheduler_is_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    pytest.importorskip("distributed")
    import socket

    with socket.socket() as sock:  # a port nothing listens on
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    monkeypatch.setenv("RINGNAV_SCHEDULER_TIMEOUT", "1s")
    spec = _spec(tmp_path, GRID)
    address = f"tcp://127.0.0.1:{port}"
    code = main(["sweep", str(spec), "--out", str(tmp_path / "o"), "--scheduler", address])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1
    assert err[0].startswith("ringnav: error: --scheduler: cannot reach the Dask scheduler")
