"""Run a sweep chunk by chunk: in-process, on a LocalCluster, or on a Dask scheduler.

Each finished chunk is written at once (``chunks/chunk-NNNNN.parquet``, via a
temporary file and an atomic rename), so an interrupted sweep keeps every chunk
it finished and a rerun of the same command skips them. When all chunks exist
they are gathered into ``results.parquet`` (row groups streamed, never all in
memory) and, for pure grids, ``results.nc``.
"""

from __future__ import annotations

import json
import os
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any, TextIO

from ringnav.batch.engine import Backend
from ringnav.errors import ConfigError, require_extra
from ringnav.scenarios.loader import Scenario
from ringnav.sweep.chunks import chunk_path, run_chunk
from ringnav.sweep.gather import gather
from ringnav.sweep.spec import SweepSpec

Log = Callable[[str], None]


def write_chunk(columns: dict[str, Any], path: Path) -> None:
    """Write a chunk's table atomically."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    tmp = path.with_suffix(".tmp")
    pq.write_table(pa.table(columns), tmp)
    os.replace(tmp, path)


class Progress:
    """A progress line with an ETA on stderr (silent when ``stream`` is None)."""

    def __init__(self, total: int, done: int, per_chunk: int, stream: TextIO | None) -> None:
        self.total, self.done, self.per_chunk, self.stream = total, done, per_chunk, stream
        self.t0 = time.perf_counter()
        self.fresh = 0

    def step(self) -> None:
        """One more chunk finished."""
        self.done += 1
        self.fresh += 1
        if self.stream is None:
            return
        elapsed = time.perf_counter() - self.t0
        left = self.total - self.done
        eta = elapsed / self.fresh * left
        pct = 100.0 * self.done / max(self.total, 1)
        width = 30
        bar = "#" * int(width * self.done / max(self.total, 1))
        end = "\n" if left == 0 else ""
        self.stream.write(
            f"\rsweep [{bar:<{width}}] {pct:5.1f}%  {self.done}/{self.total} chunks"
            f"  {elapsed:6.1f} s elapsed  eta {eta:6.1f} s{end}"
        )
        self.stream.flush()


@contextmanager
def _client(scheduler: str | None, workers: int) -> Iterator[Any]:
    from distributed import Client, LocalCluster

    if scheduler:
        client = Client(scheduler)
        try:
            yield client
        finally:
            client.close()
        return
    cluster = LocalCluster(
        n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
    )
    client = Client(cluster)
    try:
        yield client
    finally:
        client.close()
        cluster.close()


def run_sweep(
    spec: SweepSpec,
    out: Path,
    *,
    workers: int = 1,
    scheduler: str | None = None,
    backend: Backend = "auto",
    client: Any = None,
    progress: TextIO | None = sys.stderr,
    log: Log = print,
) -> Path:
    """Run (or finish) a sweep into ``out``; return the path of ``results.parquet``.

    Parameters
    ----------
    spec : SweepSpec
    out : Path
        Output folder; reused by a rerun of the same spec.
    workers : int
        1: in-process (the compiled kernel uses every core). More: a Dask
        LocalCluster of that many single-threaded worker processes.
    scheduler : str, optional
        Address of an existing Dask scheduler (``tcp://host:8786``).
    client : distributed.Client, optional
        An existing client (overrides ``workers`` and ``scheduler``).
    """
    require_extra("pyarrow", "sweep", field="sweep")
    if workers < 1:
        raise ConfigError("--workers", f"must be >= 1, got {workers}")
    base = spec.scenario()
    spec.check(base)
    out.mkdir(parents=True, exist_ok=True)
    (out / "chunks").mkdir(exist_ok=True)
    _check_spec(spec, out)
    todo = [c for c in range(spec.n_chunks) if not chunk_path(out, c).exists()]
    skipped = spec.n_chunks - len(todo)
    if skipped:
        log(
            f"{skipped} of {spec.n_chunks} chunks already done in {out}; "
            f"running the other {len(todo)}"
        )
    bar = Progress(spec.n_chunks, skipped, spec.chunk_size, progress)
    if todo and client is None and scheduler is None and workers == 1:
        for c in todo:
            write_chunk(run_chunk(spec, c, backend, base=base), chunk_path(out, c))
            bar.step()
    elif todo:
        require_extra("distributed", "sweep", field="sweep")
        if client is not None:
            _distributed(client, spec, base, todo, out, backend, bar)
        else:
            with _client(scheduler, workers) as cl:
                _distributed(cl, spec, base, todo, out, backend, bar)
    return gather(spec, out)


def _distributed(
    client: Any,
    spec: SweepSpec,
    base: Scenario,
    todo: list[int],
    out: Path,
    backend: Backend,
    bar: Progress,
) -> None:
    from distributed import as_completed

    futures = client.map(
        run_chunk, [spec] * len(todo), todo, backend=backend, threads=1, base=base, pure=False
    )
    index = {f.key: c for f, c in zip(futures, todo, strict=True)}
    try:
        for fut in as_completed(futures):
            write_chunk(fut.result(), chunk_path(out, index[fut.key]))
            bar.step()
    finally:
        client.cancel(futures)


def _check_spec(spec: SweepSpec, out: Path) -> None:
    path = out / "spec.json"
    mine = {"fingerprint": spec.fingerprint(), "spec": spec.to_json()}
    if path.exists():
        try:
            theirs = json.loads(path.read_text("utf-8"))
        except json.JSONDecodeError:
            theirs = {}
        if theirs.get("fingerprint") != mine["fingerprint"]:
            raise ConfigError(
                "--out",
                f"{out} holds the chunks of a different sweep (spec changed); "
                "use another folder or delete it",
            )
        return
    path.write_text(json.dumps(mine, indent=2) + "\n")
