"""Run a sweep chunk by chunk: in-process, on a LocalCluster, or on a Dask scheduler.

Each finished chunk is written at once (``chunks/chunk-NNNNN.parquet``, via a
temporary file and an atomic rename) with its SHA-256 beside it
(``chunk-NNNNN.sha256``), so an interrupted sweep keeps every chunk it finished
and a rerun of the same command skips them. A rerun trusts nothing on disk: a
chunk that is missing, truncated, changed or another chunk's copy is run again
(:func:`ringnav.sweep.chunks.verify_chunk`), a folder of another sweep
(``spec.json`` fingerprint) or with chunks but no ``spec.json`` is refused, and
the folder is locked against a second writer. When all chunks exist
they are gathered into ``results.parquet`` (row groups streamed, never all in
memory) and, for pure grids, ``results.nc``.
"""

from __future__ import annotations

import json
import logging
import os
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from ringnav import __version__
from ringnav.batch.engine import Backend
from ringnav.core.errors import ConfigError, require_extra
from ringnav.core.jsonio import dumps
from ringnav.core.progress import Progress
from ringnav.core.provenance import provenance
from ringnav.io.outdir import check_out_dir, locked, write_text_atomic
from ringnav.scenarios.loader import Scenario
from ringnav.sweep.chunks import chunk_path, run_chunk, verify_chunk, write_chunk
from ringnav.sweep.gather import gather
from ringnav.sweep.spec import SweepSpec

logger = logging.getLogger(__name__)

Log = Callable[[str], None]


class _Chunks:
    """Counts finished chunks for a ``progress(done, total)`` callback."""

    def __init__(self, total: int, done: int, progress: Progress | None) -> None:
        self.total, self.done, self.progress = total, done, progress
        if progress is not None:
            progress(done, total)

    def step(self) -> None:
        """One more chunk finished."""
        self.done += 1
        if self.progress is not None:
            self.progress(self.done, self.total)


#: How long to wait for ``--scheduler`` (a Dask duration such as ``"30s"``).
SCHEDULER_TIMEOUT = "RINGNAV_SCHEDULER_TIMEOUT"


@contextmanager
def _client(scheduler: str | None, workers: int) -> Iterator[Any]:
    from distributed import Client, LocalCluster

    if scheduler:
        timeout = os.environ.get(SCHEDULER_TIMEOUT, "30s")
        try:
            client = Client(scheduler, timeout=timeout)
        except (OSError, TimeoutError, ValueError) as exc:
            raise ConfigError(
                "--scheduler",
                f"cannot reach the Dask scheduler at {scheduler!r} within {timeout} "
                f"({type(exc).__name__}: {exc}); start it, check the address, or drop "
                f"--scheduler to run here (the wait is {SCHEDULER_TIMEOUT})",
            ) from None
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
    progress: Progress | None = None,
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
    progress : callable, optional
        ``progress(done, total)`` in chunks, called once at the start (with the
        chunks a rerun skips) and after each chunk; see :mod:`ringnav.core.progress`.
    """
    if workers < 1:
        raise ConfigError("--workers", f"must be >= 1, got {workers}")
    base = spec.scenario()
    spec.check(base)  # the spec is refused (exit 2) with or without the extra
    require_extra("pyarrow", "sweep", field="sweep")
    check_out_dir(out)
    with locked(out):
        return _run_locked(spec, base, out, workers, scheduler, backend, client, progress, log)


def _run_locked(
    spec: SweepSpec,
    base: Scenario,
    out: Path,
    workers: int,
    scheduler: str | None,
    backend: Backend,
    client: Any,
    progress: Progress | None,
    log: Log,
) -> Path:
    (out / "chunks").mkdir(exist_ok=True)
    _check_spec(spec, out, base)
    todo = _unverified(spec, out, log)
    skipped = spec.n_chunks - len(todo)
    logger.info(
        "sweep: %d runs in %d chunks of %d; %d to run, %d verified on disk",
        spec.size,
        spec.n_chunks,
        spec.chunk_size,
        len(todo),
        skipped,
    )
    if skipped:
        log(
            f"{skipped} of {spec.n_chunks} chunks already done in {out}; "
            f"running the other {len(todo)}"
        )
    bar = _Chunks(spec.n_chunks, skipped, progress)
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
    return gather(spec, out, provenance(base.values))


def _distributed(
    client: Any,
    spec: SweepSpec,
    base: Scenario,
    todo: list[int],
    out: Path,
    backend: Backend,
    bar: _Chunks,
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


def _unverified(spec: SweepSpec, out: Path, log: Log) -> list[int]:
    """The chunks to run: missing ones, and (said in one log line) those that fail verification."""
    todo, bad = [], []
    for c in range(spec.n_chunks):
        why = verify_chunk(spec, out, c)
        if why is not None:
            todo.append(c)
            if why != "missing":
                bad.append(f"chunk {c} {why}")
    if bad:
        shown = "; ".join(bad[:5]) + (f"; and {len(bad) - 5} more" if len(bad) > 5 else "")
        log(f"re-running {len(bad)} chunk(s) in {out} that failed verification: {shown}")
    return todo


def _check_spec(spec: SweepSpec, out: Path, base: Scenario) -> None:
    path = out / "spec.json"
    mine = {
        "fingerprint": spec.fingerprint(base),
        "spec": spec.to_json(),
        "version": __version__,
        "provenance": provenance(base.values),
    }
    if not path.exists() and any((out / "chunks").glob("chunk-*.parquet")):
        raise ConfigError(
            "--out",
            f"{out} holds sweep chunks but no spec.json, so they cannot be checked "
            "against this sweep; use another folder or delete it",
        )
    if path.exists():
        try:
            theirs = json.loads(path.read_text("utf-8"))
        except (json.JSONDecodeError, UnicodeDecodeError):
            theirs = {}
        if not isinstance(theirs, dict) or theirs.get("fingerprint") != mine["fingerprint"]:
            raise ConfigError(
                "--out",
                f"{out} holds the chunks of a different sweep (the spec, its base scenario "
                "or the ringnav version changed); use another folder or delete it",
            )
        return
    write_text_atomic(path, dumps(mine))
