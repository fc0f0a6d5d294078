"""One chunk of a sweep: pack its rows, run the batch engine, return a table."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ringnav.batch import pack, simulate_batch
from ringnav.batch.engine import Backend
from ringnav.scenarios.loader import Scenario
from ringnav.sweep.spec import SweepSpec


def chunk_path(out: Path, c: int) -> Path:
    """Where chunk ``c`` is stored."""
    return out / "chunks" / f"chunk-{c:05d}.parquet"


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
    ``status`` and ``error``.

    A pure function of ``(spec, c)``: any worker gives the same numbers. ``base``
    is ``spec.scenario()`` resolved by the caller (so workers need no files).
    """
    start, stop = chunk_bounds(spec, c)
    cols, seeds = spec.rows(start, stop)
    member = dict(cols)
    base = base if base is not None else spec.scenario()
    if "disturbance.seed" not in member and spec.seeds_matter(base):
        member["disturbance.seed"] = seeds
    inputs = pack(base, member, stop - start)
    result = simulate_batch(inputs, backend=backend, threads=threads)
    out: dict[str, Any] = {"run": np.arange(start, stop, dtype=np.int64)}
    out.update(cols)
    out["seed"] = seeds
    out.update(result.table())
    out["error"] = np.asarray(result.errors, dtype=str)
    return out
