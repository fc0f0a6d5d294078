"""The measurements behind three statements of the docs about the sampled law.

Run from the repository root (under a minute)::

    .venv/bin/python benchmarks/bench_doc_claims.py --out benchmarks/RESULTS-doc-claims.md

Each run is the ``ringnav run`` command printed beside its numbers (run through
:func:`ringnav.drivers.runner.run`, which is what the command calls):

1. docs/SLIDING-MODE.md, section 3: the steady ``|e1|`` of fig3 with the implicit
   sign against ``h max|d1| = 0.25 h``, over two windows, for ``h`` from 0.5 to 20 ms.
2. docs/REPRODUCTION.md, Fig. 2: the largest rise of the Lyapunov function V
   between two samples against ``(ks h)^2``, for fig2 and for a far start.
3. docs/SLIDING-MODE.md, section 3: the implicit sign puts the *predicted* next
   ``e1+`` on zero; the recorded ``e1`` of fig2 carries the inter-sample drift.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ringnav.drivers.runner import run
from ringnav.scenarios.loader import load_scenario
from ringnav.sim import Trajectory


def simulate(name: str, sets: Sequence[str]) -> tuple[str, Trajectory]:
    command = f"ringnav run {name}" + "".join(f" --set {s}" for s in sets) + " --out DIR"
    return command, run(load_scenario(name, list(sets))).trajectory


def band(out: list[str]) -> None:
    out += [
        "## 1. fig3, implicit sign: steady |e1| against h max|d1| = 0.25 h",
        "",
        "| command | h, ms | max abs e1 over 5 <= t <= 10 s | over t >= 15 s |",
        "|---|---:|---:|---:|",
    ]
    for h in (0.0005, 0.001, 0.002, 0.005, 0.01, 0.02):
        command, traj = simulate("fig3", ["controller.sign=implicit", f"sim.dt={h}"])
        e1 = np.abs(traj.e1)
        mid = e1[(traj.t >= 5 - 1e-9) & (traj.t <= 10 + 1e-9)].max()
        last = e1[traj.t >= 15 - 1e-9].max()
        out.append(f"| `{command}` | {h * 1e3:g} | {mid / h:.5f} h | {last / h:.5f} h |")
    out.append("")


def lyapunov_rise(out: list[str]) -> None:
    out += [
        "## 2. Largest rise of V between two samples against (ks h)^2",
        "",
        "| command | largest rise | at t, s | v_r there, m/s | (ks h)^2 "
        "| samples above | last above at t, s |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    far = ["robot.x0=7", "robot.y0=4", "reference.x0=7", "reference.y0=4"]
    for name, sets in (("fig2", []), ("fig2", [*far, "reference.rho=3", "controller.ks=1.2"])):
        command, traj = simulate(name, sets)
        sc = load_scenario(name, sets)
        h, ks = sc["sim.dt"], sc["controller.ks"]
        rise = np.diff(traj.signals["V"])
        k = int(np.argmax(rise))
        above = np.flatnonzero(rise > (ks * h) ** 2)
        last = f"{traj.t[above[-1]]:.3g}" if above.size else "-"
        out.append(
            f"| `{command}` | {rise[k]:.3g} | {traj.t[k]:.3g} | {traj.signals['v_r'][k]:.3g} "
            f"| {(ks * h) ** 2:.3g} | {above.size} of {rise.size} | {last} |"
        )
    out.append("")


def recorded_e1(out: list[str]) -> None:
    out += [
        "## 3. fig2, implicit sign: the recorded e1 (the predicted e1+ is exactly 0)",
        "",
        "| command | samples with e1 = 0 | max abs e1, t >= 1 s | t >= 5 s | t >= 15 s |",
        "|---|---:|---:|---:|---:|",
    ]
    for h in (0.01, 0.005, 0.0025):
        command, traj = simulate("fig2", ["controller.sign=implicit", f"sim.dt={h}"])
        e1 = np.abs(traj.e1)
        cells = " | ".join(f"{e1[traj.t >= t0 - 1e-9].max():.3g} m" for t0 in (1, 5, 15))
        out.append(f"| `{command}` | {int(np.sum(e1 == 0))} of {e1.size} | {cells} |")
    out.append("")


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, help="write the markdown here (default: stdout)")
    args = parser.parse_args(argv)
    out = ["# Measurements behind three statements of the docs", ""]
    out += ["Written by `benchmarks/bench_doc_claims.py`; no timings, so no machine.", ""]
    band(out)
    lyapunov_rise(out)
    recorded_e1(out)
    text = "\n".join(out)
    if args.out:
        args.out.write_text(text, "utf-8")
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
