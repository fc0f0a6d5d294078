"""A sweep on a full disk: one line naming the file, no temporary left, no native crash, and a
resumed sweep gives the results of an uninterrupted one."""

from __future__ import annotations

import errno
import os
import resource
import signal
import subprocess
import sys
from collections.abc import Callable, Iterator
from contextlib import AbstractContextManager
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("pyarrow")
pytest.importorskip("xarray")
pytest.importorskip("h5netcdf")
import pyarrow.parquet as pq
import xarray as xr

from ringnav.cli import main
from ringnav.io.outdir import LOCK_NAME
from ringnav.sweep import chunks, execute

Limit = Callable[[int], AbstractContextManager[None]]


def _sweep(spec: Path, out: Path) -> int:
    return main(["sweep", str(spec), "--out", str(out), "--backend", "numpy", "--quiet"])


def _results(out: Path) -> tuple[Any, Any]:
    """The table (a DataFrame) and the grid (a Dataset) of a finished sweep."""
    rows = pq.read_table(out / "results.parquet").to_pandas()
    with xr.open_dataset(out / "results.nc", engine="h5netcdf") as ds:
        grid = ds.load()
    return rows, grid


def _same_results(out: Path, ref: Path) -> None:
    rows, grid = _results(out)
    ref_rows, ref_grid = _results(ref)
    assert rows.equals(ref_rows)  # NaN where the other has NaN
    assert grid.identical(ref_grid)


def _debris(out: Path) -> list[str]:
    return sorted(str(p.relative_to(out)) for p in out.rglob(".*") if p.name != LOCK_NAME)


def _one_line(capsys: pytest.CaptureFixture[str]) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    return err.strip()


@pytest.fixture
def reference(sweep: tuple[Path, Path], tmp_path: Path) -> Path:
    """The same sweep, uninterrupted."""
    spec, _ = sweep
    assert _sweep(spec, tmp_path / "reference") == 0
    return tmp_path / "reference"


def test_a_chunk_on_a_full_disk_is_run_again_by_the_resume(
    sweep: tuple[Path, Path],
    reference: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
    write_limit: Limit,
) -> None:
    spec, out = sweep
    real = execute.write_chunk
    calls = []

    def second_fails(columns: dict[str, Any], path: Path) -> None:
        calls.append(path)
        if len(calls) != 2:
            return real(columns, path)
        with write_limit(1024):  # pyarrow's native write fails, as on a full disk
            return real(columns, path)

    monkeypatch.setattr(execute, "write_chunk", second_fails)
    assert _sweep(spec, out) == 2
    assert _one_line(capsys) == (
        f"ringnav: error: {out}/chunks/chunk-00001.parquet: File too large"
    )
    assert _debris(out) == []
    assert sorted(p.name for p in (out / "chunks").iterdir()) == [
        "chunk-00000.parquet", "chunk-00000.sha256",
    ]  # fmt: skip
    monkeypatch.setattr(execute, "write_chunk", real)
    assert _sweep(spec, out) == 0
    _same_results(out, reference)


def test_a_chunk_whose_checksum_hit_the_fault_is_run_again(
    sweep: tuple[Path, Path],
    reference: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    spec, out = sweep
    real = chunks.write_text_atomic

    def failing(path: Path, text: str) -> None:
        if path.name == "chunk-00001.sha256":
            raise OSError(errno.EIO, os.strerror(errno.EIO), str(path))
        real(path, text)

    monkeypatch.setattr(chunks, "write_text_atomic", failing)
    assert _sweep(spec, out) == 2
    assert (
        _one_line(capsys) == f"ringnav: error: {out}/chunks/chunk-00001.sha256: Input/output error"
    )
    assert (out / "chunks" / "chunk-00001.parquet").is_file()  # whole, but without its checksum
    monkeypatch.setattr(chunks, "write_text_atomic", real)
    assert main(["sweep", str(spec), "--out", str(out), "--backend", "numpy"]) == 0
    assert "chunk 1 has no checksum file" in capsys.readouterr().err  # the log line
    _same_results(out, reference)


_WRITE_UNDER_LIMIT = """
import resource, signal, sys
from ringnav.cli import main
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
resource.setrlimit(resource.RLIMIT_FSIZE, (int(sys.argv[1]), resource.RLIM_INFINITY))
sys.exit(main(sys.argv[2:]))
"""


def test_a_full_disk_in_the_netcdf_gather_is_one_line_not_a_crash(
    sweep: tuple[Path, Path], reference: Path
) -> None:
    """h5py crashed here (SIGSEGV at exit after a traceback per object it freed)."""
    spec, out = sweep
    assert _sweep(spec, out) == 0
    sizes = {name: (out / name).stat().st_size for name in ("results.parquet", "results.nc")}
    assert sizes["results.parquet"] < sizes["results.nc"], sizes
    limit = (sizes["results.parquet"] + sizes["results.nc"]) // 2  # the table fits, the grid not
    for name in sizes:
        (out / name).unlink()
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    argv = ["sweep", str(spec), "--out", str(out), "--backend", "numpy", "--quiet"]
    done = subprocess.run(
        [sys.executable, "-c", _WRITE_UNDER_LIMIT, str(limit), *argv],
        capture_output=True, text=True, env=env, timeout=300, check=False,
    )  # fmt: skip
    assert done.returncode == 2, done.stderr[-2000:]
    assert done.stderr == f"ringnav: error: {out}/results.nc: File too large\n"
    assert _debris(out) == []
    assert not (out / "results.nc").exists()
    assert _sweep(spec, out) == 0  # the resume gathers again
    _same_results(out, reference)


@pytest.fixture
def small_disk(tmp_path: Path) -> Iterator[Path]:
    """A 1 MiB tmpfs (needs root and permission to mount; skipped otherwise)."""
    if not sys.platform.startswith("linux"):
        pytest.skip("tmpfs is Linux's")
    disk = tmp_path / "disk"
    disk.mkdir()
    try:
        mount = subprocess.run(
            ["mount", "-t", "tmpfs", "-o", "size=1m", "tmpfs", str(disk)],
            capture_output=True, timeout=30, check=False,
        )  # fmt: skip
    except OSError:
        pytest.skip("no mount command")
    if mount.returncode != 0:
        pytest.skip(f"mounting a tmpfs is not permitted here: {mount.stderr.decode().strip()}")
    try:
        yield disk
    finally:
        subprocess.run(["umount", "-l", str(disk)], capture_output=True, timeout=30, check=False)


def _write_forever(fh: Any) -> None:
    while True:
        fh.write(b"\0" * 4096)


def _fill(disk: Path, leave: int) -> Path:
    """Fill ``disk`` to the last byte, then free ``leave`` bytes (whole pages)."""
    filler = disk / "filler"
    with open(filler, "wb", buffering=0) as fh, pytest.raises(OSError, match="No space"):
        _write_forever(fh)
    page = os.sysconf("SC_PAGE_SIZE")
    os.truncate(filler, max(0, filler.stat().st_size - -(-leave // page) * page))
    return filler


def test_a_real_full_disk_in_the_gather_then_a_resume(
    sweep: tuple[Path, Path],
    reference: Path,
    small_disk: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    spec, _ = sweep
    out = small_disk / "out"
    assert _sweep(spec, out) == 0
    table = (out / "results.parquet").stat().st_size
    for name in ("results.parquet", "results.nc"):
        (out / name).unlink()
    filler = _fill(small_disk, table + 4096)  # room for the table, not for the grid
    assert _sweep(spec, out) == 2
    assert _one_line(capsys) == f"ringnav: error: {out}/results.nc: No space left on device"
    assert _debris(out) == []
    filler.unlink()
    assert _sweep(spec, out) == 0
    _same_results(out, reference)


def test_the_limit_helper_really_limits(tmp_path: Path, write_limit: Limit) -> None:
    """The fixture the other tests lean on: a write past the limit fails with EFBIG."""
    before = signal.getsignal(signal.SIGXFSZ)
    with write_limit(1024), pytest.raises(OSError, match="File too large") as info:
        (tmp_path / "big").write_bytes(b"x" * 4096)
    assert info.value.errno == errno.EFBIG
    assert signal.getsignal(signal.SIGXFSZ) == before  # restored
    assert resource.getrlimit(resource.RLIMIT_FSIZE)[0] != 1024  # restored
