"""One chunk of a sweep: run its rows on the base's batch engine, return a table."""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

import numpy as np

from ringnav.batch.engine import Backend
from ringnav.io.outdir import atomic_path, write_text_atomic
from ringnav.io.parquet import arrow_table
from ringnav.scenarios.batch_runs import batch_runner
from ringnav.scenarios.engines import batch_engine_for
from ringnav.scenarios.loader import Scenario
from ringnav.sweep.spec import SweepSpec, table_column


def chunk_path(out: Path, c: int) -> Path:
    """Where chunk ``c`` is stored."""
    return out / "chunks" / f"chunk-{c:05d}.parquet"


def checksum_path(chunk: Path) -> Path:
    """The checksum file of a chunk (``sha256sum`` format: ``HEX  NAME``)."""
    return chunk.with_suffix(".sha256")


def sha256_file(path: Path) -> str:
    """The SHA-256 of a file's bytes, hex."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def write_chunk(columns: dict[str, Any], path: Path) -> None:
    """Write a chunk's table and its checksum, each atomically (temporary name + rename).

    The Parquet file lands first, its checksum second: a chunk interrupted in
    between has no checksum and is run again by a resume.
    """
    import pyarrow.parquet as pq

    with atomic_path(path) as tmp:
        pq.write_table(arrow_table(columns), tmp)  # every column with its unit
        digest = sha256_file(tmp)
    write_text_atomic(checksum_path(path), f"{digest}  {path.name}\n")


def verify_chunk(spec: SweepSpec, out: Path, c: int) -> str | None:
    """Why chunk ``c`` in ``out`` cannot be trusted, or None when it is whole and this chunk's.

    Checks, in order: the file exists, its checksum file names it and matches its
    bytes (a truncated or replaced file fails here), it reads as Parquet, and its
    ``run`` column is exactly this chunk's run ids (a copy of another chunk fails
    here, even with its checksum copied too).
    """
    import pyarrow.parquet as pq

    path = chunk_path(out, c)
    if not path.is_file():
        return "missing"
    try:
        recorded = checksum_path(path).read_text("utf-8").split()
    except (OSError, UnicodeDecodeError):
        return "has no checksum file"
    if len(recorded) != 2 or recorded[1] != path.name:
        return "has a checksum file of another chunk"
    if recorded[0] != sha256_file(path):
        return "does not match its checksum (truncated or changed)"
    try:
        runs = pq.read_table(path, columns=["run"]).column("run").to_numpy()
    except Exception as exc:  # pyarrow raises several types for a damaged file
        return f"is not a readable chunk ({type(exc).__name__})"
    start, stop = chunk_bounds(spec, c)
    if runs.shape != (stop - start,) or not np.array_equal(runs, np.arange(start, stop)):
        got = f"{runs[0]}..{runs[-1]}" if runs.size else "none"
        return f"holds runs {got}, expected {start}..{stop - 1}"
    return None


def chunk_bounds(spec: SweepSpec, c: int) -> tuple[int, int]:
    """First and one-past-last run index of chunk ``c``."""
    start = c * spec.chunk_size
    return start, min(spec.size, start + spec.chunk_size)


def run_chunk(
    spec: SweepSpec,
    c: int,
    backend: Backend = "auto",
    threads: int | None = None,
    base: Scenario | None = None,
) -> dict[str, Any]:
    """Simulate chunk ``c`` and return its columns.

    The columns are ``run``, every varied field, ``seed``, every metric,
    ``status`` and ``error``. The base's entry in the engine table runs them
    (:func:`ringnav.scenarios.engines.batch_engine_for`, its batch run).

    A pure function of ``(spec, c)``: any worker gives the same numbers. ``base``
    is ``spec.scenario()`` resolved by the caller (so workers need no files).
    """
    start, stop = chunk_bounds(spec, c)
    cols, seeds = spec.rows(start, stop)
    base = base if base is not None else spec.scenario()
    run = batch_runner(batch_engine_for(base))
    member = dict(cols)
    if "disturbance.seed" not in member and spec.seeds_matter(base):
        member["disturbance.seed"] = seeds
    out: dict[str, Any] = {"run": np.arange(start, stop, dtype=np.int64)}
    out.update({k: table_column(k, v) for k, v in cols.items()})
    out["seed"] = seeds
    out.update(run(base, member, seeds, backend=backend, threads=threads).table())
    return out
