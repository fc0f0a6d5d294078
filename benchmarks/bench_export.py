"""Time and size of the exports of a 20 s Fig. 2 run (1 kHz): ROS 2 bag and GIFs.

Run: ``.venv/bin/python benchmarks/bench_export.py [--out benchmarks/RESULTS-export.md]``
(needs the ``ros`` extra; the MuJoCo GIF row needs ``physics`` and headless GL).
Each case is timed ``--repeat`` times; the best is reported.
"""

from __future__ import annotations

import argparse
import os
import platform
import tempfile
import time
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

from machine import cpu_model
from ringnav.drivers.runner import RunResult, run
from ringnav.io.bag import BagOptions, write_run_bag
from ringnav.scenarios.loader import load_scenario
from ringnav.viz.animate import AnimationOptions, animate_run


def folder_size(path: Path) -> int:
    return sum(p.stat().st_size for p in path.rglob("*") if p.is_file())


def _version(name: str) -> str:
    try:
        return version(name)
    except PackageNotFoundError:
        return "not installed"


def mujoco_row(result: RunResult, tmp: Path, repeat: int) -> tuple[str, int, float, int]:
    """The MuJoCo replay GIF's row, or a row saying why it could not be made."""
    from ringnav.core.errors import MissingExtraError
    from ringnav.viz.mujoco_replay import RendererUnavailable, animate_mujoco

    best = float("inf")
    try:
        for r in range(repeat):
            gif = tmp / f"mujoco{r}.gif"
            t0 = time.perf_counter()
            anim = animate_mujoco(result.trajectory.signals, gif, ring=result.ring, title="fig2")
            best = min(best, time.perf_counter() - t0)
    except (MissingExtraError, RendererUnavailable) as exc:
        return (f"GIF (MuJoCo): not made: {exc}", 0, float("nan"), 0)
    label = f"GIF (MuJoCo, MUJOCO_GL={os.environ.get('MUJOCO_GL')}), {anim.frames} frames"
    return (label, anim.frames, best, gif.stat().st_size)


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
        for gif_opts in (AnimationOptions(), AnimationOptions(size=4.0, dpi=80)):
            best = float("inf")
            for r in range(args.repeat):
                gif = Path(tmp) / f"anim{r}.gif"
                t0 = time.perf_counter()
                anim = animate_run(result, gif, gif_opts)
                best = min(best, time.perf_counter() - t0)
            px = round(gif_opts.size * gif_opts.dpi)
            default = " (default)" if gif_opts == AnimationOptions() else ""
            label = f"GIF (matplotlib), {anim.frames} frames, {px}x{px} px{default}"
            rows.append((label, anim.frames, best, gif.stat().st_size))
        rows.append(mujoco_row(result, Path(tmp), args.repeat))

    lines = [
        "# Export benchmark: 20 s Fig. 2 run at 1 kHz (20 001 samples)",
        "",
        f"Simulation itself: {sim_s:.2f} s. Best of {args.repeat} runs per case.",
        "",
        "| output | messages / frames | write time [s] | size [kB] |",
        "| --- | ---: | ---: | ---: |",
        *(f"| {lab} | {n} | {t:.2f} | {size / 1000:.0f} |" for lab, n, t, size in rows),
        "",
        f"Machine: {cpu_model()}, nproc {len(os.sched_getaffinity(0))}; "
        f"Python {platform.python_version()}; numpy {version('numpy')}, "
        f"matplotlib {version('matplotlib')}, pillow {version('pillow')}, "
        f"rosbags {version('rosbags')}, mujoco {_version('mujoco')}.",
        "",
    ]
    text = "\n".join(lines)
    print(text)
    if args.out:
        args.out.write_text(text)


if __name__ == "__main__":
    main()
