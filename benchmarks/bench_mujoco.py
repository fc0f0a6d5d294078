"""Speed of the MuJoCo replica as a multiple of real time, with the controller in the loop.

Usage::

    python benchmarks/bench_mujoco.py [--repeat 3] [--t-final 30] \
        [--out benchmarks/RESULTS-mujoco.md]

Pins itself to one CPU core, then times, best of ``--repeat``:

* ``physics only``: ``mujoco.mj_step`` of the replica with constant wheel
  setpoints, no Python per step beyond the call (the ceiling);
* ``exp6 replica``: the full runtime path of ``ringnav run exp6`` -- MuJoCo,
  encoders and IMU models, odometry + gyro estimator, the law (26)-(27) at
  50 Hz, limits and wheel-speed conversion -- without writing outputs;
* the same at a 2 ms physics step (gyro at 250 Hz so its period stays a whole
  number of steps), and the kinematic plant through the same runtime.

The real-time factor is simulated seconds (calibration included) over the
process's CPU seconds, so other load on the machine does not count against it;
wall-clock seconds are reported beside it.
"""

from __future__ import annotations

import argparse
import os
import platform
from collections.abc import Callable
from pathlib import Path

from machine import best_cpu, cpu_model, pin_to_one_core


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--t-final", type=float, default=30.0)
    ap.add_argument("--out", type=Path, default=None, help="write a markdown results file")
    args = ap.parse_args()
    pin_to_one_core()

    import mujoco
    import numpy as np

    import ringnav
    from ringnav.plants.diffdrive import DiffDriveParams, mjcf
    from ringnav.scenarios.build_robot import run_robot
    from ringnav.scenarios.loader import load_scenario

    tf = args.t_final

    def physics_only(timestep: float) -> Callable[[], float]:
        def go() -> float:
            m = mujoco.MjModel.from_xml_string(mjcf(DiffDriveParams(timestep=timestep)))
            d = mujoco.MjData(m)
            d.ctrl[:] = (8.0, 9.0)
            n = round(tf / timestep)
            mujoco.mj_step(m, d, nstep=n)
            return n * timestep

        return go

    def replica(*sets: str) -> Callable[[], float]:
        sc = load_scenario("exp6", [f"sim.t_final={tf}", *sets])

        def go() -> float:
            run_robot(sc)
            return tf + sc["estimator.calibration_time"]

        return go

    cases = [
        ("physics only, 1 ms step", physics_only(1e-3)),
        ("physics only, 2 ms step", physics_only(2e-3)),
        ("exp6 replica (MuJoCo, 1 ms step) -- the default", replica()),
        (
            "exp6 replica (MuJoCo, 2 ms step, gyro 250 Hz)",
            replica("plant.timestep=0.002", "sensors.gyro_rate=250"),
        ),
        ("exp6 replica (kinematic plant, 1 ms step)", replica("plant.kind='kinematic'")),
    ]
    rows = []
    for name, fn in cases:
        sim, cpu, wall = best_cpu(fn, args.repeat)
        rows.append((name, sim, cpu, wall))
        print(
            f"{name}: {sim:.0f} s simulated in {cpu:.3f} s CPU ({wall:.3f} s wall): "
            f"{sim / cpu:.0f}x real time"
        )

    lines = [
        "# MuJoCo replica: speed as a multiple of real time",
        "",
        "Measured by `python benchmarks/bench_mujoco.py"
        + (f" --t-final {tf:g}" if tf != 30.0 else "")
        + f" --repeat {args.repeat}` (best of {args.repeat}),",
        "pinned to one core. Real-time factor = simulated seconds (including the 1 s gyro",
        "calibration) / CPU seconds of the process.",
        "",
        "| case | simulated [s] | CPU [s] | wall [s] | real-time factor |",
        "|---|---|---|---|---|",
    ]
    lines += [f"| {n} | {s:.0f} | {c:.3f} | {w:.3f} | {s / c:.0f}x |" for n, s, c, w in rows]
    lines += [
        "",
        "Machine: "
        f"{os.cpu_count()} CPUs (nproc), {cpu_model()}; Python {platform.python_version()}, "
        f"numpy {np.__version__}, mujoco {mujoco.__version__}, ringnav {ringnav.__version__}.",
        "",
    ]
    if args.out is not None:
        args.out.write_text("\n".join(lines))
        print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
