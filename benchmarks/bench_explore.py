"""Latency of ``ringnav explore``: compute per change, and input-to-redraw in a real browser.

Two measurements, side by side in one run:

1. **Compute**: what the server does on every change of the page, for a 20 s
   Fig. 2 run at 1 kHz (20 001 samples) from random starts: the controls
   validated into a scenario (``Explorer.scenario``, the CLI's loader and
   checks) and run (``run_view``, i.e. ``ringnav.drivers.runner.run`` on the compiled
   single-run kernel). Target: at most 50 ms.
2. **Input to redraw**: ``ringnav explore fig2`` served locally and driven in
   headless Chromium by Playwright: from the browser's ``pointerup`` of a drag
   of the start (or the Enter key in a gain's box) to the second animation
   frame after the new trajectory arrived (BokehJS has drawn it by then).
   This includes the websocket round trip, the server's compute and the
   transfer of what the page draws (the path at most 2 500 samples, each time
   plot its 700 buckets' minimum and maximum).

Needs the ``explore`` and ``browser`` extras and the Debian package
``chromium``. Rerun from the repository root with::

    python benchmarks/bench_explore.py --out benchmarks/RESULTS-explore.md
"""

from __future__ import annotations

import argparse
import importlib.metadata as md
import math
import os
import platform
import random
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from machine import cpu_model
from ringnav.explore.model import Explorer, run_view
from ringnav.explore.probe import POINT_JS

#: Timestamps of the user's last input, taken by the page itself.
INPUT_JS = """() => {
  window.addEventListener("pointerup", () => { window.rn_input = performance.now(); }, true);
  window.addEventListener("keydown", (e) => {
    if (e.key == "Enter") { window.rn_input = performance.now(); } }, true);
  const src = Bokeh.documents[0].get_model_by_name("trajectory");
  src.connect(src.properties.data.change, () => { window.rn_arrived = performance.now(); });
}"""


def percentiles(ms: list[float]) -> tuple[float, float, float]:
    a = np.asarray(ms)
    return float(np.percentile(a, 50)), float(np.percentile(a, 95)), float(a.max())


def compute_times(n: int, seed: int = 1) -> list[float]:
    """Milliseconds of validate + run for ``n`` random starts (after one warm-up run)."""
    rng = random.Random(seed)
    ex = Explorer.open("fig2")
    run_view(ex.scenario())  # compiles or loads the kernel
    out = []
    for _ in range(n):
        moved = ex.start_moved(
            rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-math.pi, math.pi)
        )
        t0 = time.perf_counter()
        view = run_view(moved.scenario())
        out.append(1e3 * (time.perf_counter() - t0))
        assert len(view.series["t"]) == 20001
    return out


def callback_times(n: int, seed: int = 2) -> list[float]:
    """Milliseconds of the page's whole Python callback for a moved start (no browser):
    validate, run, and prepare what is drawn (samples, envelopes, metrics, export TOML)."""
    from concurrent.futures import ThreadPoolExecutor

    from bokeh.document import Document

    from ringnav.explore.app import ExplorerPage

    rng = random.Random(seed)
    with ThreadPoolExecutor(max_workers=1) as pool:
        page = ExplorerPage(Document(), Explorer.open("fig2"), pool)
        out = []
        for _ in range(n):
            x, y = rng.uniform(-5, 5), rng.uniform(-5, 5)
            t0 = time.perf_counter()
            page.start.data = {"x": [x], "y": [y]}  # what a drag does on the server
            out.append(1e3 * (time.perf_counter() - t0))
            assert page.scenario["robot.x0"] == x
    return out


def serve() -> tuple[subprocess.Popen[str], str]:
    proc = subprocess.Popen(
        [sys.executable, "-m", "ringnav", "explore", "fig2", "--no-browser", "--port", "0"],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    assert proc.stdout is not None
    for line in proc.stdout:
        if "serving http://" in line:
            return proc, line.split("serving ", 1)[1].split()[0]
    raise SystemExit("ringnav explore did not start")


def _wait(page: Any, count: int) -> tuple[float, float]:
    """Milliseconds from the input to the new data's arrival, and to its redraw."""
    page.wait_for_function(
        f"window.ringnav_drawn && window.ringnav_drawn.count > {count}", timeout=30_000
    )
    arrived, drawn = page.evaluate(
        "[window.rn_arrived - window.rn_input, window.ringnav_drawn.at - window.rn_input]"
    )
    return float(arrived), float(drawn)


Pairs = list[tuple[float, float]]


def browser_latencies(drags: int, typing: int) -> tuple[Pairs, Pairs, str]:
    from playwright.sync_api import sync_playwright

    chromium = os.environ.get("RINGNAV_CHROMIUM") or shutil.which("chromium")
    if not chromium:
        raise SystemExit("needs the Debian package 'chromium'")
    proc, url = serve()
    try:
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=chromium)
            version = browser.version
            page = browser.new_page(viewport={"width": 1700, "height": 1200})
            page.goto(url)
            page.locator(".rn-metrics").get_by_text("peak |v| (m/s)", exact=True).wait_for(
                timeout=60_000
            )
            page.evaluate(INPUT_JS)
            drag_ms = []
            for i in range(drags + 1):
                n = page.evaluate("window.ringnav_drawn ? window.ringnav_drawn.count : 0")
                x, y = page.evaluate(POINT_JS, "start")
                step = 40 if i % 2 == 0 else -40
                page.mouse.move(x, y)
                page.mouse.down()
                page.mouse.move(x + step, y - step / 2, steps=4)
                page.mouse.up()
                ms = _wait(page, n)
                if i:  # the first redraw warms BokehJS up
                    drag_ms.append(ms)
            type_ms = []
            box = page.locator(".rn-controller-k1 input")
            for i in range(typing):
                n = page.evaluate("window.ringnav_drawn.count")
                box.fill(f"{0.8 + 0.01 * (i % 2 + 1):.2f}")
                box.press("Enter")
                type_ms.append(_wait(page, n))
            browser.close()
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=20)
    return drag_ms, type_ms, version


def machine(chromium: str) -> list[str]:
    model = cpu_model()
    vers = ", ".join(f"{p} {md.version(p)}" for p in ("numpy", "numba", "bokeh", "playwright"))
    return [
        f"- CPU: {model}, nproc = {os.cpu_count()}; load average while measured "
        f"{os.getloadavg()[0]:.1f} (the machine was shared with other work)",
        f"- Python {platform.python_version()} on {platform.system()} {platform.machine()}",
        f"- {vers}; headless Chromium {chromium}",
    ]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    ap.add_argument("--runs", type=int, default=30, help="compute repeats (default 30)")
    ap.add_argument("--drags", type=int, default=30, help="drags in the browser (default 30)")
    ap.add_argument("--typing", type=int, default=15, help="typed values (default 15)")
    ap.add_argument("--out", type=Path, help="write the results markdown here")
    args = ap.parse_args()
    compute = compute_times(args.runs)
    callback = callback_times(args.runs)
    drag_ms, type_ms, chromium = browser_latencies(args.drags, args.typing)
    rows = [
        ("compute per change: validate + run, 20 s Fig. 2 at 1 kHz", compute),
        ("server callback per drag: compute + what is drawn (no browser)", callback),
        ("browser: drag of the start, pointerup to data arrived", [a for a, _ in drag_ms]),
        ("browser: drag of the start, pointerup to redraw", [d for _, d in drag_ms]),
        ("browser: gain typed + Enter, keydown to data arrived", [a for a, _ in type_ms]),
        ("browser: gain typed + Enter, keydown to redraw", [d for _, d in type_ms]),
    ]
    lines = [
        "# Explorer latency",
        "",
        "Written by `benchmarks/bench_explore.py`; all rows measured side by side in one run.",
        "Compute: `Explorer.scenario()` (the CLI's loader and checks) and `run_view()`",
        "(`ringnav.drivers.runner.run` on the compiled single-run kernel) of a 20 s Fig. 2 run at",
        "dt = 1 ms (20 001 samples), from random starts. Server callback: the page's whole",
        "Python callback for a drag (compute, then the path samples, the time plots'",
        "envelopes, the metrics table and the export TOML). Browser: `ringnav explore fig2` in",
        "headless Chromium (Playwright), from the page's `pointerup` (drag) or `keydown`",
        "(Enter) to the second animation frame after the new trajectory arrived; this",
        "includes the websocket round trip, the compute, the transfer of what is drawn",
        "and BokehJS drawing it in software (no GPU). Target for the compute: at most 50 ms.",
        "",
        "| what | n | p50 (ms) | p95 (ms) | max (ms) |",
        "|---|---:|---:|---:|---:|",
    ]
    for label, ms in rows:
        p50, p95, top = percentiles(ms)
        lines.append(f"| {label} | {len(ms)} | {p50:.1f} | {p95:.1f} | {top:.1f} |")
    lines += ["", "Machine:", "", *machine(chromium), ""]
    text = "\n".join(lines)
    print(text)
    if args.out:
        args.out.write_text(text)


if __name__ == "__main__":
    main()
