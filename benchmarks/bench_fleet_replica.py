"""Speed of the fleet replica (N robots in one MuJoCo world) as a multiple of real time.

Usage::

    python benchmarks/bench_fleet_replica.py [--repeat 2] [--t-final 60] \
        [--out benchmarks/RESULTS-fleet-replica.md]

Pins itself to one CPU core, then times, best of ``--repeat``, for N = 3 and 5:

* ``physics only``: ``mujoco.mj_step`` of the N-robot world (robot-robot
  contacts on) with constant wheel setpoints, the robots apart (the ceiling);
* ``fleet replica``: the full path of ``ringnav run fleet-replica`` without
  writing outputs -- one MuJoCo world at 1 ms, each robot's encoders and gyro,
  its odometry + gyro estimator and its 50 Hz loop, the fleet's phase
  coordination, the law (26)-(27), the CBF filter, the diff_drive limits, and
  the contact check between robots. N = 3 is the bundled scenario; N = 5 draws
  seeded starts in the annulus 0.3 m to 1.5 m about the ring's centre. A last
  row runs two robots whose declared footprint (``fleet.radius``) is too small
  for their bodies, without the filter: the distance metric sees no collision,
  the physics counts the contacts.

The real-time factor is simulated seconds (the gyro calibration included) over
the process's CPU seconds, so other load on the machine does not count against
it; wall-clock seconds are reported beside it. Each replica row also reports
what the run did (the robots' and the references' gap errors, collisions by
distance, contacts between bodies), so a fast but wrong run would show.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import platform
from collections.abc import Callable
from pathlib import Path
from typing import Any

from machine import best_cpu, cpu_model, pin_to_one_core

#: The N = 5 case: the bundled scenario with seeded starts around the ring.
FIVE = ["fleet.n=5", "fleet.starts=[]", "fleet.start_annulus=[0.3, 1.5]", "fleet.start_seed=1"]
#: Two robots told they are 5 cm in radius, no filter, a 0.22 rad target gap (15 cm on
#: the ring): safe for the distance metric, but the chassis are 23 cm long.
TOO_SMALL = [
    "fleet.n=2",
    'fleet.starts=[[0.69, 0, "-pi/2"], [0.5695, 0.3896, "0.6 - pi/2"]]',
    "fleet.spacing=gaps",
    'fleet.gaps=[0.22, "2*pi - 0.22"]',
    "fleet.safety=false",
    "fleet.radius=0.05",
    "fleet.margin=0",
    "fleet.gain=0.5",
]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--t-final", type=float, default=60.0)
    ap.add_argument("--out", type=Path, default=None, help="write a markdown results file")
    args = ap.parse_args()
    pin_to_one_core()

    import mujoco
    import numpy as np

    import ringnav
    from ringnav.drivers.fleet_run import run_fleet
    from ringnav.fleet.metrics import fleet_series
    from ringnav.plants.diffdrive import DiffDriveParams
    from ringnav.plants.mujoco_world import MujocoWorld
    from ringnav.scenarios.loader import load_scenario

    tf = args.t_final

    def physics_only(n: int) -> Callable[[], tuple[float, Any]]:
        def go() -> tuple[float, Any]:
            world = MujocoWorld(DiffDriveParams(timestep=1e-3), n)
            a = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
            world.place(np.column_stack((3 * np.cos(a), 3 * np.sin(a), a)))
            for i in range(n):
                world.plant(i).set_wheel_speeds(8.0, 9.0)
            steps = round(tf / 1e-3)
            world.step(steps)  # in blocks of 50 steps, the contacts checked after each
            return steps * 1e-3, {"body_contacts": world.contacts}

        return go

    def replica(*sets: str) -> Callable[[], tuple[float, Any]]:
        sc = load_scenario("fleet-replica", [f"sim.t_final={tf}", *sets])

        def go() -> tuple[float, Any]:
            res = run_fleet(sc)
            traj = res.trajectory
            # the same gaps in the robots' own estimates (x_hat, y_hat), as they coordinate
            sig = traj.signals
            seen = dataclasses.replace(traj, signals={**sig, "x": sig["x_hat"], "y": sig["y_hat"]})
            late = traj.t > tf - 10.0
            gaps = {
                key: float(np.max(fleet_series(tr, res.ring)["max_gap_error_deg"][late]))
                for key, tr in (("late_gap", traj), ("late_gap_hat", seen))
            }
            return tf + sc["estimator.calibration_time"], {**res.metrics, **gaps}

        return go

    cases = [
        ("physics only, 3 robots", 3, physics_only(3)),
        ("fleet replica, 3 robots (fleet-replica)", 3, replica()),
        ("physics only, 5 robots", 5, physics_only(5)),
        ("fleet replica, 5 robots (seeded starts)", 5, replica(*FIVE)),
        ("fleet replica, 2 robots declared 5 cm in radius, no filter", 2, replica(*TOO_SMALL)),
    ]

    def what(m: dict[str, Any]) -> str:
        if "time_to_spacing" not in m:
            return f"{m['body_contacts']} body contacts"
        spaced = m["time_to_spacing"]
        when = "not reached" if spaced is None or spaced != spaced else f"at {spaced:.1f} s"
        return (
            f"every gap within 2 deg {when}; largest robot gap error over the last 10 s "
            f"{m['late_gap']:.2f} deg (in their estimates {m['late_gap_hat']:.2f} deg), "
            f"of the references at the end {m['final_max_ref_gap_error_deg']:.2g} deg; "
            f"min distance {m['min_distance']:.2f} m; {m['collisions']} collisions, "
            f"{m['body_contacts']} body contacts ({m['body_contact_time']:.1f} s in contact)"
        )

    rows = []
    for name, n, fn in cases:
        (sim, m), cpu, wall = best_cpu(fn, args.repeat)
        rows.append((name, n, sim, cpu, wall, m))
        print(
            f"{name}: {sim:.0f} s simulated in {cpu:.3f} s CPU ({wall:.3f} s wall): "
            f"{sim / cpu:.1f}x real time; {what(m)}"
        )

    lines = [
        "# Fleet replica: speed as a multiple of real time",
        "",
        "Measured by `python benchmarks/bench_fleet_replica.py"
        + (f" --t-final {tf:g}" if tf != 60.0 else "")
        + f" --repeat {args.repeat}` (best of {args.repeat}),",
        "pinned to one core. Real-time factor = simulated seconds (including the 1 s gyro",
        "calibration) / CPU seconds of the process. One MuJoCo world at a 1 ms step; each",
        "robot with its own sensors, estimator and 50 Hz loop.",
        "",
        "| case | N | simulated [s] | CPU [s] | wall [s] | real-time factor | the run |",
        "|---|---|---|---|---|---|---|",
    ]
    lines += [
        f"| {name} | {n} | {s:.0f} | {c:.3f} | {w:.3f} | {s / c:.1f}x | {what(m)} |"
        for name, n, s, c, w, m in rows
    ]
    lines += [
        "",
        "Machine: "
        f"{os.cpu_count()} CPUs (nproc), {cpu_model()}; Python {platform.python_version()}, "
        f"numpy {np.__version__}, mujoco {mujoco.__version__}, ringnav {ringnav.__version__}; "
        f"load average {os.getloadavg()[0]:.1f} at the end.",
        "",
    ]
    if args.out is not None:
        args.out.write_text("\n".join(lines))
        print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
