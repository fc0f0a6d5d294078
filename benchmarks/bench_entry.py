"""Rerun the entry benchmark and write ``benchmarks/RESULTS-entry.md``.

Usage (from the repository root)::

    python benchmarks/bench_entry.py [--out DIR]

Runs ``ringnav.benchmark.benchmark`` with its defaults (every method, the 72
starts, 40 s runs at a 2 ms control period, kinematic plant), without
disturbance and with the paper's Fig. 3 disturbance, writes the full outputs
into DIR/nominal and DIR/fig3 (default DIR ``results/benchmark``) and a results
file with the summary tables, the wall-clock time of each method and the
machine description.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from importlib import metadata
from pathlib import Path

from machine import cpu_model
from ringnav.benchmark import BenchmarkConfig, benchmark


def machine() -> list[str]:
    """nproc, CPU model, Python and package versions."""
    cpu = cpu_model()
    pkgs = ", ".join(
        f"{p} {metadata.version(p)}" for p in ("ringnav", "numpy", "scipy", "matplotlib")
    )
    return [
        f"- nproc: {os.cpu_count()}",
        f"- CPU: {cpu}",
        f"- Python {platform.python_version()} on {platform.system()} {platform.machine()}",
        f"- {pkgs}",
    ]


def main() -> int:
    """Run and write the results file next to this script."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="results/benchmark", help="output folder")
    args = parser.parse_args()
    out = Path(args.out)
    lines = [
        "# Entry benchmark: results",
        "",
        "Produced by `python benchmarks/bench_entry.py`: the same as",
        "`ringnav benchmark --out DIR` and `ringnav benchmark --out DIR --disturbance fig3`,",
        "all methods of both runs measured one after the other on this machine.",
        "",
        "## Machine",
        "",
        *machine(),
        "",
    ]
    for disturbance in ("none", "fig3"):
        t0 = time.perf_counter()
        sub = out / ("nominal" if disturbance == "none" else disturbance)
        result = benchmark(sub, config=BenchmarkConfig(disturbance=disturbance), log=print)
        total = time.perf_counter() - t0
        summary = (sub / "summary.md").read_text()
        title = "no disturbance" if disturbance == "none" else "Fig. 3 disturbance"
        lines += [
            f"# Run with {title}",
            "",
            f"Total wall-clock time (simulation, tables and plots): {total:.1f} s; per method:",
            "",
            *(f"- {name}: {res.seconds:.1f} s" for name, res in result.results.items()),
            "",
            summary.replace("# Entry benchmark\n", "", 1),
        ]
    path = Path(__file__).with_name("RESULTS-entry.md")
    path.write_text("\n".join(lines))
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
