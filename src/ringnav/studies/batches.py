"""A study's batch, run by its base's entry in the engine table, with progress.

A batch study (entry map, gains, disturbance bound) gives its base scenario and
the member columns; :func:`run_members` looks up the base's engine
(:func:`~ringnav.scenarios.engines.batch_engine_for`) and runs its batch run
(:func:`~ringnav.scenarios.batch_runs.batch_runner`), as ``ringnav sweep`` runs
a chunk. The batch engine runs the members in at most
:data:`~ringnav.scenarios.batch_runs.CHUNKS` calls, so ``progress(done, total)``
counts the members done (:mod:`ringnav.core.progress`); the result carries the
metrics, status, final states and the kernel that ran
(:class:`~ringnav.scenarios.batch_runs.BatchRun`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from ringnav.batch.engine import Backend
from ringnav.core.progress import Progress
from ringnav.scenarios.batch_runs import BatchRun, batch_runner
from ringnav.scenarios.engines import batch_engine_for
from ringnav.scenarios.loader import Scenario


def run_members(
    sc: Scenario,
    columns: Mapping[str, Any],
    *,
    backend: Backend = "auto",
    progress: Progress | None = None,
) -> BatchRun:
    """Member ``i`` of ``sc`` with ``columns[key][i]`` for each key, on the engine table.

    A bad value anywhere in a column is refused before any member runs. The members'
    seeds are their indices (a random disturbance draws from its ``disturbance.seed``,
    a column or the base's).
    """
    size = len(next(iter(columns.values()))) if columns else 0
    run = batch_runner(batch_engine_for(sc))
    return run(sc, columns, np.arange(size, dtype=np.int64), backend=backend, progress=progress)
