"""Rerun the fleet baselines study and write ``benchmarks/RESULTS-fleet-baselines.md``.

Usage (from the repository root)::

    python benchmarks/bench_fleet_baselines.py [--out DIR] [--reuse]

Runs ``ringnav study fleet-baselines --out DIR`` (default DIR
``results/fleet-baselines``; 9 episodes x 5 methods, tens of minutes on a shared
2-core machine) and writes a results file with its summary table (``baselines.md``),
the peak slow-down of each robot of ``fleet-merge`` for ours and ``circle-splay``
(four more runs), the wall-clock time and the machine. ``--reuse`` writes the
results file from a study already in DIR (the same command's output) without
running the study again (the four runs are made).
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
from ringnav.studies.fleet_baselines import merge_slowdowns, run_study
from ringnav.studies.tables import StudyRun


def machine() -> list[str]:
    """nproc, CPU model, load average, Python and package versions."""
    cpu = cpu_model()
    pkgs = ", ".join(f"{p} {metadata.version(p)}" for p in ("ringnav", "numpy", "scipy"))
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    return [
        f"- nproc: {os.cpu_count()}, load average {load}",
        f"- CPU: {cpu}",
        f"- Python {platform.python_version()} on {platform.system()} {platform.machine()}",
        f"- {pkgs}",
    ]


def main() -> int:
    """Run (or reuse) the study and write the results file next to this script."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default="results/fleet-baselines", help="the study's folder")
    p.add_argument("--reuse", action="store_true", help="write the results of a study in --out")
    args = p.parse_args()
    out = Path(args.out)
    path = Path(__file__).with_name("RESULTS-fleet-baselines.md")
    wall = "not measured (--reuse: the study in the folder was run before)"
    marker = "- wall-clock time of the study: "
    if args.reuse and path.exists():  # keep the time measured when the study ran
        for line in path.read_text("utf-8").splitlines():
            if line.startswith(marker) and line.endswith(" s"):
                wall = (
                    line[len(marker) :] + " (when the study ran; this file rewritten with --reuse)"
                )
    if not args.reuse:
        t0 = time.perf_counter()
        run_study(StudyRun(out=out, log=lambda s: print(s, file=sys.stderr)))
        wall = f"{time.perf_counter() - t0:.0f} s"
    table = (out / "baselines.md").read_text("utf-8")
    per_robot = [
        "| filter | method | robot 0 | robot 1 | robot 2 | robot 3 | robot 4 (entering) |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in merge_slowdowns():
        cells = " | ".join(f"{v:.4f}" for v in r["peak_slowdown"])
        per_robot.append(f"| {'on' if r['safety'] else 'off'} | {r['method']} | {cells} |")
    text = "\n".join(
        [
            "# Fleet baselines: results",
            "",
            "Produced by `python benchmarks/bench_fleet_baselines.py`, which runs",
            "`ringnav study fleet-baselines --out results/fleet-baselines` (docs/FLEET.md,",
            "Baselines). The per-run rows are in that folder's `baselines.csv`.",
            "",
            "## Machine",
            "",
            *machine(),
            f"- wall-clock time of the study: {wall}",
            "",
            "## Summary",
            "",
            table,
            "## fleet-merge: peak slow-down per robot, m/s",
            "",
            "Whom each method slows (`merge_slowdowns`): robots 0-3 circulate from the start.",
            "",
            *per_robot,
            "",
        ]
    )
    path.write_text(text, "utf-8")
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
