"""Batch simulation: many closed-loop runs at once, each with its own parameters.

``pack(base_scenario, {"robot.x0": xs, ...})`` builds the batch,
``simulate_batch(inputs)`` runs it (compiled with numba when ``ringnav[fast]``
is installed, vectorized numpy otherwise) and returns per-member metrics (the
keys of ``metrics.json``), final states and status, streamed without storing
time series.
"""

from ringnav.batch.engine import (
    BACKENDS,
    STATUS_DIVERGED,
    STATUS_INVALID,
    STATUS_OK,
    BatchResult,
    has_numba,
    simulate_batch,
)
from ringnav.batch.layout import METRICS
from ringnav.batch.pack import MEMBER_KEYS, BatchInputs, pack, pack_scenarios

__all__ = [
    "BACKENDS",
    "MEMBER_KEYS",
    "METRICS",
    "STATUS_DIVERGED",
    "STATUS_INVALID",
    "STATUS_OK",
    "BatchInputs",
    "BatchResult",
    "has_numba",
    "pack",
    "pack_scenarios",
    "simulate_batch",
]
