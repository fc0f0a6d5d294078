"""Robot-steps/s of the compiled fleet kernel per fleet size N (``ringnav.fleet.batch``).

Packs ``--episodes`` seeded episodes of ``fleet-splay`` per N (``fleet.start_seed``
0, 1, ...; the study's horizon, 3 laps and 1 s) once, then times
:func:`ringnav.fleet.batch.simulate_episodes` on them, on the calling thread
(``threads=1``) and on every core numba sees, ``--repeat`` times each (the best
is reported: the machine is shared; on one thread also its CPU time, which other
jobs on the machine disturb less than the wall time). The kernel is compiled (or its cache
loaded) before the timing; packing is not timed. A robot-step is one robot over
one control period (``N x steps`` per episode). The last column extrapolates the
parallel time to the kernel's share of the full study (10^4 episodes for each N
timed). Writes ``benchmarks/RESULTS-fleet-kernel.md``. Run from the repository root::

    .venv/bin/python benchmarks/bench_fleet_kernel.py                # 40 episodes per N
    .venv/bin/python benchmarks/bench_fleet_kernel.py --episodes 200 --n 5,10
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from pathlib import Path

import numba

from ringnav.fleet.batch import Episode, pack_episode, simulate_episodes
from ringnav.scenarios.build import build_sim
from ringnav.scenarios.build_fleet import build_fleet
from ringnav.scenarios.loader import load_scenario
from ringnav.sim.loop import SimConfig
from ringnav.studies.fleet import EPISODES, horizon

HERE = Path(__file__).resolve().parent
BASE = "fleet-splay"


def episodes(n: int, count: int, t_final: float) -> tuple[list[Episode], SimConfig]:
    """``count`` seeded episodes of ``BASE`` with ``n`` robots, and their timing."""
    out, cfg = [], None
    for seed in range(count):
        sc = load_scenario(BASE, [f"sim.t_final={t_final!r}", f"fleet.n={n}",
                                  f"fleet.start_seed={seed}"])  # fmt: skip
        setup, cfg = build_fleet(sc), build_sim(sc)
        out.append(pack_episode(setup.fleet, setup.q0, setup.s0))
    assert cfg is not None
    return out, cfg


def best_time(
    eps: list[Episode], cfg: SimConfig, threads: int | None, repeat: int
) -> tuple[float, float]:
    """The least wall time and the least CPU time of the calling thread of ``repeat``
    runs of the kernel on ``eps``, s (the CPU time counts only with ``threads=1``)."""
    wall = cpu = float("inf")
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.thread_time()
        simulate_episodes(eps, cfg, backend="numba", threads=threads)
        wall = min(wall, time.perf_counter() - t0)
        cpu = min(cpu, time.thread_time() - c0)
    return wall, cpu


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=40, help="episodes per N (default 40)")
    ap.add_argument("--n", default="2,5,10,20", help="fleet sizes (default 2,5,10,20)")
    ap.add_argument("--repeat", type=int, default=3, help="timings per case, best kept")
    ap.add_argument("--out", type=Path, default=HERE / "RESULTS-fleet-kernel.md")
    args = ap.parse_args()
    sizes = [int(v) for v in args.n.split(",")]
    mu = float(load_scenario(BASE).get("reference.mu"))
    t_final = horizon(mu)
    warm, warm_cfg = episodes(2, 1, 0.1)
    for threads in (1, None):  # compile (or load) the serial and the parallel kernel
        simulate_episodes(warm, warm_cfg, backend="numba", threads=threads)
    n_threads = numba.get_num_threads()
    rows = []
    total = 0.0
    for n in sizes:
        eps, cfg = episodes(n, args.episodes, t_final)
        steps = args.episodes * n * cfg.n_steps
        serial, cpu = best_time(eps, cfg, 1, args.repeat)
        par, _ = best_time(eps, cfg, None, args.repeat)
        full = par * EPISODES / args.episodes
        total += full
        load = os.getloadavg()[0]
        rows.append(
            f"| {n} | {args.episodes} | {steps:.3g} | {serial:.2f} s | {cpu:.2f} s | "
            f"{1e6 * cpu / steps:.3f} us | {steps / serial:.3g} | {par:.2f} s | "
            f"{steps / par:.3g} | {load:.1f} | {full / 60:.1f} min |"
        )
        print(rows[-1], flush=True)
    load3 = os.getloadavg()
    lines = [
        "# The compiled fleet kernel: robot-steps/s per fleet size",
        "",
        "Written by `benchmarks/bench_fleet_kernel.py` (do not edit by hand).",
        "",
        f"- command: `python benchmarks/bench_fleet_kernel.py --episodes {args.episodes} "
        f"--n {args.n} --repeat {args.repeat}`",
        f"- `{BASE}` episodes (`fleet.start_seed` 0-{args.episodes - 1}; starts 0.6-6 m from "
        f"the centre of a 2 m ring, neighbours, filter on), {t_final:g} s each at dt = 10 ms; "
        "packing not timed, best of the repeats",
        f"- machine: {os.cpu_count()} cores ({platform.processor() or platform.machine()}), "
        f"numba {numba.__version__} with {n_threads} threads, Python {platform.python_version()}",
        f"- load average at the end (1, 5, 15 min): {load3[0]:.1f}, {load3[1]:.1f}, "
        f"{load3[2]:.1f} (a shared machine; the 1-min load after each size is in its row)",
        "",
        f"| N | episodes | robot-steps | 1 thread | its CPU time | CPU per robot-step | "
        f"robot-steps/s | {n_threads} threads | robot-steps/s | load | "
        f"10^4 episodes ({n_threads} threads) |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
        *rows,
        "",
        f"The kernel's share of the full study ({EPISODES} episodes for each N above), "
        f"extrapolated linearly: {total / 60:.1f} min on {n_threads} threads (building and "
        "packing the episodes and writing the sweep's results not included).",
        "",
    ]
    args.out.write_text("\n".join(lines), encoding="utf-8")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
