"""The entry benchmark: the VdP reference against the methods users already use.

:func:`run_benchmark` simulates every method of :data:`METHODS` from a fixed
:class:`StartSet` under the same robot limits; :func:`benchmark` also writes
the tables and plots (the library call behind ``ringnav benchmark``).
"""

from ringnav.benchmark.methods import (
    METHODS,
    BenchmarkSetup,
    Method,
    method_named,
    replica_setup,
)
from ringnav.benchmark.run import PLANTS, BenchmarkConfig, BenchmarkResult, run_benchmark
from ringnav.benchmark.starts import HEADINGS, StartSet
from ringnav.benchmark.write import benchmark

__all__ = [
    "HEADINGS",
    "METHODS",
    "PLANTS",
    "BenchmarkConfig",
    "BenchmarkResult",
    "BenchmarkSetup",
    "Method",
    "StartSet",
    "benchmark",
    "method_named",
    "replica_setup",
    "run_benchmark",
]
