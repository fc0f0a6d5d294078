"""A study's batch run in chunks of members, so that its progress can be shown.

The members of a batch are independent (each is its own closed loop), so the
batch of ``pack(sc, columns)`` run in chunks of rows gives the same metrics,
final states and status as one call (``tests/studies/test_study_outputs.py``);
``progress(done, total)`` counts the members done, as ``ringnav sweep`` counts
its chunks (:mod:`ringnav.core.progress`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from ringnav.batch import simulate_batch
from ringnav.batch.engine import Backend, BatchResult
from ringnav.core.progress import Progress
from ringnav.scenarios.loader import Scenario
from ringnav.scenarios.pack import pack

#: The batch is split into at most this many chunks (one progress step each).
CHUNKS = 20


def simulate_in_chunks(
    sc: Scenario,
    columns: Mapping[str, Any],
    *,
    backend: Backend = "auto",
    progress: Progress | None = None,
    chunks: int = CHUNKS,
) -> BatchResult:
    """``simulate_batch(pack(sc, columns))`` in at most ``chunks`` calls, reporting progress.

    Every column is checked for the whole batch first (one :func:`pack` of the
    first row would not see a bad value further down): the whole batch is packed
    once, so a refusal comes before any member runs.
    """
    size = len(next(iter(columns.values()))) if columns else 0
    if progress is None or size == 0:
        return simulate_batch(pack(sc, columns), backend=backend)
    pack(sc, columns)  # refuse a bad column before the first chunk runs
    step = max(1, math.ceil(size / max(1, chunks)))
    parts: list[BatchResult] = []
    progress(0, size)
    for start in range(0, size, step):
        rows = slice(start, min(size, start + step))
        part = {k: _rows(v, rows) for k, v in columns.items()}
        parts.append(simulate_batch(pack(sc, part), backend=backend))
        progress(rows.stop, size)
    return BatchResult(
        metrics=np.concatenate([p.metrics for p in parts]),
        final=np.concatenate([p.final for p in parts]),
        status=np.concatenate([p.status for p in parts]),
        errors=tuple(e for p in parts for e in p.errors),
        backend=parts[0].backend,
    )


def _rows(values: Any, rows: slice) -> Any:
    # a column is an array or a list (lane schedules are lists of sequences)
    return values[rows] if isinstance(values, np.ndarray) else list(values)[rows]
