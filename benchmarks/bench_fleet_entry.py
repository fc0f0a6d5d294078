"""Fleet entry from any start within 4 rho; writes ``benchmarks/RESULTS-fleet-entry.md``.

Usage (from the repository root)::

    python benchmarks/bench_fleet_entry.py [--starts 8] [--seed 0]

Runs ``ringnav.drivers.fleet_entry.entry_check``: ``fleet-merge`` (four robots circulating,
one entering) once per seeded start of the entering robot, uniform over the disc
of radius 4 rho with a seeded heading, 90 s at dt = 20 ms. The results file lists
every start and the totals: collisions, closest pair, and the largest deceleration,
slow-down and filter speed cut imposed on the circulating robots, with the
documented bound.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

from bench_entry import machine
from ringnav.drivers.fleet_entry import entry_check

SETS = ("sim.dt=0.02", "sim.max_step=0.02", "sim.t_final=90.0")


def main() -> int:
    """Run and write the results file next to this script."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--starts", type=int, default=8, help="number of seeded starts")
    parser.add_argument("--seed", type=int, default=0, help="seed of the starts")
    args = parser.parse_args()
    t0 = time.perf_counter()
    bound, cases = entry_check(args.starts, seed=args.seed, sets=SETS)
    wall = time.perf_counter() - t0
    fmt = "| {:.2f}, {:.2f}, {:.2f} | {:.2f} | {} | {:.3f} | {:.4f} | {:.4f} | {:.3f} | {} | {} |"
    rows = []
    for c in cases:
        r = math.hypot(c.start[0], c.start[1]) / 2.0
        rows.append(fmt.format(
            *c.start, r, c.collisions, c.min_distance, c.peak_deceleration, c.peak_slowdown,
            c.peak_filter_speed_cut,
            "-" if math.isnan(c.joined_at) else f"{c.joined_at:.1f}",
            "-" if math.isnan(c.time_to_spacing) else f"{c.time_to_spacing:.1f}",
        ))  # fmt: skip
    reached = [c for c in cases if not math.isnan(c.time_to_spacing)]
    lines = [
        "# Fleet entry from any start within 4 rho: results",
        "",
        f"Produced by `python benchmarks/bench_fleet_entry.py --starts {args.starts} "
        f"--seed {args.seed}`: `fleet-merge` with `--set {' '.join(SETS)}`, the entering robot",
        "(robot 4) from each seeded start (uniform over the disc of radius 4 rho = 8 m about",
        "the ring centre, heading uniform; starts closer than 0.5 m to a circulating robot's",
        "start drawn again). Circulating robots: robots 0-3, over the whole run.",
        "",
        "## Machine",
        "",
        *machine(),
        "",
        "## Totals",
        "",
        f"- starts: {len(cases)}; wall time {wall:.0f} s",
        f"- collisions: {sum(c.collisions for c in cases)}",
        f"- closest pair: {min(c.min_distance for c in cases):.3f} m (collision below 0.3 m)",
        f"- largest deceleration imposed on a circulating robot: "
        f"{max(c.peak_deceleration for c in cases):.4f} m/s^2 (documented bound {bound:.3f} m/s^2)",
        f"- largest slow-down of a circulating reference: "
        f"{max(c.peak_slowdown for c in cases):.4f} m/s (bound c mu rho = 0.3 m/s)",
        f"- largest speed the filter took off a circulating robot: "
        f"{max(c.peak_filter_speed_cut for c in cases):.3f} m/s",
        f"- spacing reached (+-2 deg) within 90 s: {len(reached)} of {len(cases)}",
        "",
        "## Every start",
        "",
        "| start x, y, theta | r / rho | collisions | min distance, m | peak decel, m/s^2 "
        "| peak slow-down, m/s | filter speed cut, m/s | joined at, s | time to spacing, s |",
        "|---|---|---|---|---|---|---|---|---|",
        *rows,
        "",
    ]
    path = Path(__file__).with_name("RESULTS-fleet-entry.md")
    path.write_text("\n".join(lines), "utf-8")
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
