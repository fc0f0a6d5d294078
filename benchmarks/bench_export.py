"""Time and size of the exports of a 20 s Fig. 2 run (1 kHz): ROS 2 bag and GIF.

Run: ``.venv/bin/python benchmarks/bench_export.py [--out benchmarks/RESULTS-export.md]``
(needs the ``ros`` extra). Each case is timed ``--repeat`` times; the best is reported.
"""

from __future__ import annotations

import argparse
import platform
import tempfile
import time
from importlib.metadata import version
from pathlib import Path

from ringnav.io.bag import BagOptions, write_run_bag
from ringnav.runner import run
from ringnav.scenarios.loader import load_scenario
from ringnav.viz.animate import AnimationOptions, animate_run


def folder_size(path: Path) -> int:
    return sum(p.stat().st_size for p in path.rglob("*") if p.is_file())


def cpu_model() -> str:
    for line in Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("model name"):
            return line.split(":", 1)[1].strip()
    return platform.processor() or "unknown"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", type=Path, help="write the markdown table here")
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()

    t0 = time.perf_counter()
    result = run(load_scenario("fig2"))
    sim_s = time.perf_counter() - t0
    cases = [
        ("bag, 100 Hz, zstd chunks (default)", BagOptions()),
        ("bag, 100 Hz, uncompressed", BagOptions(compress=False)),
        ("bag, every sample (1 kHz), zstd chunks", BagOptions(rate=None)),
    ]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for k, (label, opts) in enumerate(cases):
            best = float("inf")
            for r in range(args.repeat):
                path = Path(tmp) / f"bag{k}_{r}"
                t0 = time.perf_counter()
                summary = write_run_bag(result, path, opts)
                best = min(best, time.perf_counter() - t0)
            rows.append((label, summary.messages, best, folder_size(path)))
        best = float("inf")
        for r in range(args.repeat):
            gif = Path(tmp) / f"anim{r}.gif"
            t0 = time.perf_counter()
            anim = animate_run(result, gif, AnimationOptions())
            best = min(best, time.perf_counter() - t0)
        rows.append(
            (f"GIF, {anim.frames} frames, 320x320 px", anim.frames, best, gif.stat().st_size)
        )

    lines = [
        "# Export benchmark: 20 s Fig. 2 run at 1 kHz (20 001 samples)",
        "",
        f"Simulation itself: {sim_s:.2f} s. Best of {args.repeat} runs per case.",
        "",
        "| output | messages / frames | write time [s] | size [kB] |",
        "| --- | ---: | ---: | ---: |",
        *(f"| {lab} | {n} | {t:.2f} | {size / 1000:.0f} |" for lab, n, t, size in rows),
        "",
        f"Machine: {cpu_model()}, nproc {len(__import__('os').sched_getaffinity(0))}; "
        f"Python {platform.python_version()}; numpy {version('numpy')}, "
        f"matplotlib {version('matplotlib')}, pillow {version('pillow')}, "
        f"rosbags {version('rosbags')}.",
        "",
    ]
    text = "\n".join(lines)
    print(text)
    if args.out:
        args.out.write_text(text)


if __name__ == "__main__":
    main()
