"""Agent-steps/s of the PettingZoo fleet env (``ringnav.envs.RingFleetParallelEnv``), filter on.

One episode of ``fleet-50`` with ``fleet.n`` robots (default 20; all-to-all coupling,
admission and the CBF filter on) over ``--seconds`` of simulated time at its 20 ms
period, stepped through the env with a zero residual (the law alone) and with uniform
random residuals, and the same run of :func:`ringnav.fleet.simulate_fleet` (the numpy
fleet loop the env drives). An agent-step is one robot over one control period. The
process is pinned to one core and each case's CPU time is the best of ``--repeat``
(the machine is shared). Writes ``benchmarks/RESULTS-fleet-env.md``. Run from the
repository root::

    .venv/bin/python benchmarks/bench_fleet_env.py
"""

from __future__ import annotations

import argparse
import platform
from collections.abc import Callable
from pathlib import Path

import numpy as np

from machine import best_cpu, cpu_model, pin_to_one_core
from ringnav.envs import RingFleetParallelEnv
from ringnav.fleet import simulate_fleet
from ringnav.scenarios.build import build_sim
from ringnav.scenarios.build_fleet import build_fleet
from ringnav.scenarios.loader import load_scenario

HERE = Path(__file__).resolve().parent
BASE = "fleet-50"


def env_episode(env: RingFleetParallelEnv, random: bool) -> Callable[[], int]:
    """One episode from ``reset(seed=0)``: its step count."""

    def run() -> int:
        rng = np.random.default_rng(0)
        env.reset(seed=0)
        steps = 0
        while env.agents:
            acts = {a: rng.uniform(-1, 1, 2) if random else np.zeros(2) for a in env.agents}
            env.step(acts)
            steps += 1
        return steps

    return run


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=20, help="robots (default 20)")
    ap.add_argument("--seconds", type=float, default=10.0, help="simulated s (default 10)")
    ap.add_argument("--repeat", type=int, default=3, help="timings per case, best kept")
    ap.add_argument("--out", type=Path, default=HERE / "RESULTS-fleet-env.md")
    args = ap.parse_args()
    pin_to_one_core()
    overrides = {"fleet.n": args.n, "sim.t_final": args.seconds}
    env = RingFleetParallelEnv(scenario=BASE, overrides=overrides, collision_ends=False)
    sc = load_scenario(BASE).with_overrides(overrides)
    setup, cfg = build_fleet(sc), build_sim(sc)

    def numpy_loop() -> int:
        return int(simulate_fleet(setup.fleet, setup.q0, setup.s0, cfg).t.shape[0] - 1)

    cases = (
        ("env, zero residual (the law alone)", env_episode(env, False)),
        ("env, uniform random residuals", env_episode(env, True)),
        ("`simulate_fleet` (the numpy loop the env drives)", numpy_loop),
    )
    rows = []
    for name, fn in cases:
        steps, cpu, wall = best_cpu(fn, args.repeat)
        rate = args.n * steps / cpu
        rows.append(
            f"| {name} | {steps} | {cpu:.2f} s | {rate:.3g} | {wall:.2f} s | "
            f"{args.n * steps / wall:.3g} |"
        )
        print(rows[-1], flush=True)
    lines = [
        "# The PettingZoo fleet env: agent-steps/s, filter on",
        "",
        "Written by `benchmarks/bench_fleet_env.py` (do not edit by hand).",
        "",
        f"- command: `python benchmarks/bench_fleet_env.py --n {args.n} --seconds "
        f"{args.seconds:g} --repeat {args.repeat}`",
        f"- `{BASE}` with `fleet.n = {args.n}` (all-to-all coupling, admission, CBF filter "
        f"on), one episode of {args.seconds:g} s at dt = {cfg.dt:g} s from `reset(seed=0)`",
        f"- machine: {cpu_model()} ({platform.machine()}), one core, Python "
        f"{platform.python_version()}; CPU time, best of {args.repeat}",
        "",
        "| case | steps | CPU | agent-steps per CPU-second | wall | agent-steps/s |",
        "|---|---|---|---|---|---|",
        *rows,
        "",
    ]
    args.out.write_text("\n".join(lines))


if __name__ == "__main__":
    main()
