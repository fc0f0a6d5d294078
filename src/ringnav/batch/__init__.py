"""Batch simulation: many closed-loop runs at once, each with its own parameters.

``ringnav.scenarios.pack.pack(base_scenario, {"robot.x0": xs, ...})`` builds the
batch (:class:`BatchInputs`; the packing reads scenarios, so it sits above this
engine), ``simulate_batch(inputs)`` runs it (compiled with numba when ``ringnav[fast]``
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
from ringnav.batch.pack import BatchInputs

__all__ = [
    "BACKENDS",
    "METRICS",
    "STATUS_DIVERGED",
    "STATUS_INVALID",
    "STATUS_OK",
    "BatchInputs",
    "BatchResult",
    "has_numba",
    "simulate_batch",
]
