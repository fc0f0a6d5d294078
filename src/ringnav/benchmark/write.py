"""``ringnav benchmark``: run the entry benchmark and write its tables and plots."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import asdict
from pathlib import Path
from typing import Any

from ringnav.benchmark.methods import METHODS, BenchmarkSetup, Method, replica_setup
from ringnav.benchmark.report import write_tables
from ringnav.benchmark.run import BenchmarkConfig, BenchmarkResult, Log, run_benchmark
from ringnav.benchmark.starts import StartSet
from ringnav.core.jsonio import dumps
from ringnav.core.progress import Progress
from ringnav.core.provenance import provenance
from ringnav.io.outdir import write_text_atomic


def benchmark(
    out: Path,
    *,
    setup: BenchmarkSetup | None = None,
    starts: StartSet | None = None,
    config: BenchmarkConfig | None = None,
    methods: Sequence[Method] = METHODS,
    figures: bool = True,
    log: Log | None = None,
    progress: Progress | None = None,
    scenario: Mapping[str, Any] | None = None,
) -> BenchmarkResult:
    """Run the benchmark and write ``runs.csv``, ``summary.csv`` (each with its units
    sidecar), ``summary.md``, ``setup.json`` and ``plots/start*.png`` into ``out``.

    ``setup.json`` holds the provenance record; with ``scenario`` (the flat values
    of the benchmark scenario the setup was built from) its hash too.
    """
    config = config or BenchmarkConfig()
    setup = setup or (replica_setup() if config.plant == "mujoco" else BenchmarkSetup())
    starts = starts or StartSet(ring=setup.ring)
    result = run_benchmark(
        setup=setup, starts=starts, config=config, methods=methods, log=log, progress=progress
    )
    write_tables(result, out)
    meta = {
        "setup": asdict(setup),
        "starts": asdict(starts),
        "config": asdict(config),
        "methods": {m.name: m.label for m in methods},
        "provenance": provenance(scenario),
    }
    write_text_atomic(out / "setup.json", dumps(meta, default=str))
    if figures:
        from ringnav.benchmark.figures import save_overlays

        save_overlays(result, out / "plots")
    return result
