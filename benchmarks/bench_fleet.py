"""Wall time of ``ringnav study fleet`` (seeded fleet episodes per fleet size, compiled kernel).

Runs the study (:func:`ringnav.studies.fleet.run_study`, in-process: the compiled
fleet kernel on every core numba sees) with ``--episodes`` episodes per fleet
size, times each size separately (one study per size, so that each has its own
wall time), and extrapolates linearly to the full study (10^4 episodes per size):
episodes are independent, so the time is linear in their number. The kernel is
compiled (or its cache loaded) before the timing. Writes the summary of every size
and the times to ``benchmarks/RESULTS-fleet.md``. Run from the repository root::

    .venv/bin/python benchmarks/bench_fleet.py                  # 500 episodes per size
    .venv/bin/python benchmarks/bench_fleet.py --episodes 10000  # the full study
"""

from __future__ import annotations

import argparse
import os
import platform
import tempfile
import time
from pathlib import Path

import numba

from ringnav.fleet.batch import pack_episode, simulate_episodes
from ringnav.scenarios.build import build_sim
from ringnav.scenarios.build_fleet import build_fleet
from ringnav.scenarios.loader import load_scenario
from ringnav.studies.fleet import BASE, EPISODES, SIZES, horizon, run_study

HERE = Path(__file__).resolve().parent


def warm_up() -> None:
    """Compile the fleet kernel (or load its cache) outside the timing."""
    sc = load_scenario(BASE, ["sim.t_final=0.1", "fleet.n=2"])
    setup = build_fleet(sc)
    simulate_episodes([pack_episode(setup.fleet, setup.q0, setup.s0)], build_sim(sc))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=500, help="episodes per size (default 500)")
    ap.add_argument("--out", type=Path, default=HERE / "RESULTS-fleet.md")
    args = ap.parse_args()
    warm_up()
    rows, tables = [], []
    total = 0.0
    with tempfile.TemporaryDirectory() as tmp:
        for n in SIZES:
            t0 = time.perf_counter()
            written = run_study(
                Path(tmp) / f"n{n}", episodes=args.episodes, sizes=(n,), log=lambda s: None
            )
            wall = time.perf_counter() - t0
            total += wall
            tables.append(written[-1].read_text("utf-8").splitlines())
            full = wall * EPISODES / args.episodes
            rows.append(f"| {n} | {args.episodes} | {wall:.1f} s | {full / 60:.1f} min |")
            print(rows[-1], flush=True)
    base = load_scenario(BASE)
    mu = float(base.get("reference.mu"))
    load = os.getloadavg()
    full_total = total * EPISODES / args.episodes
    lines = [
        "# `ringnav study fleet`: measured time",
        "",
        "Written by `benchmarks/bench_fleet.py` (do not edit by hand).",
        "",
        f"- command: `python benchmarks/bench_fleet.py --episodes {args.episodes}` "
        f"(each size run as `ringnav study fleet --episodes {args.episodes} --n N`, in-process)",
        f"- base `{BASE}` (`fleet-splay`: rho = 2 m, starts 0.6-6 m from the centre, "
        f"neighbours, filter on; with eps = {base.get('reference.eps'):g} and barrier rate "
        f"{base.get('fleet.barrier_rate'):g} 1/s), "
        f"{horizon(mu):g} s per episode at dt = 10 ms",
        f"- machine: {os.cpu_count()} cores ({platform.processor() or platform.machine()}), "
        f"numba {numba.__version__} with {numba.get_num_threads()} threads, "
        f"Python {platform.python_version()}",
        f"- load average while it ran (1, 5, 15 min, at the end): "
        f"{load[0]:.1f}, {load[1]:.1f}, {load[2]:.1f} (a shared machine: other jobs ran)",
        "",
        "| N | episodes | wall time | extrapolated to 10^4 episodes |",
        "|---|---|---|---|",
        *rows,
        f"| all | {args.episodes} x {len(SIZES)} | {total:.1f} s | {full_total / 60:.1f} min |",
        "",
        "The extrapolation is linear (the episodes are independent). What the episodes found:",
        "",
    ]
    head = tables[0][:2]
    body = [t for table in tables for t in table[2:]]
    lines += [*head, *body, ""]
    args.out.write_text("\n".join(lines), encoding="utf-8")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
