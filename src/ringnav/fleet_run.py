"""Run a fleet scenario and write its outputs: the library call behind ``ringnav run`` for fleets.

``scenario.kind = 'fleet'`` scenarios (docs/FLEET.md) run here: the engine check
(:mod:`ringnav.scenarios.engines`), the size estimate, the build with its checks
(:mod:`ringnav.scenarios.build_fleet`), the loop (:func:`ringnav.fleet.simulate_fleet`)
and the metrics (:mod:`ringnav.fleet.metrics`).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from ringnav.fleet import FLEET_SIGNALS, simulate_fleet
from ringnav.fleet.metrics import fleet_metrics as compute_fleet_metrics
from ringnav.fleet.metrics import fleet_series
from ringnav.io.outdir import RUN_FILES, locked, staged
from ringnav.io.timeseries import write_table
from ringnav.jsonio import dumps
from ringnav.limits import RunEstimate, check_run
from ringnav.progress import Progress
from ringnav.provenance import provenance
from ringnav.results import FleetResult
from ringnav.scenarios.build import build_ring, build_sim
from ringnav.scenarios.build_fleet import build_fleet
from ringnav.scenarios.engines import FLEET, check_engine
from ringnav.scenarios.loader import Scenario

if TYPE_CHECKING:  # pragma: no cover
    from ringnav.io.bag import BagSummary
    from ringnav.io.options import BagOptions

#: The files a fleet run owns in its folder (a rerun removes the stale ones).
FLEET_FILES: tuple[str, ...] = (
    *RUN_FILES, "fleet.csv", "fleet.units.json", "robot_*.csv", "robot_*.units.json",
)  # fmt: skip


def check_fleet_budget(sc: Scenario) -> RunEstimate:
    """The size estimate of a fleet run (every robot's signals), refused above the limits."""
    n = int(sc["fleet.n"])
    return check_run(
        t_final=sc["sim.t_final"],
        dt=sc["sim.dt"],
        max_step=sc["sim.max_step"],
        signals=n * (len(FLEET_SIGNALS) + 1),
        hold=sc["disturbance.hold"] if sc.get("disturbance.kind") == "random" else None,
    )


def run_fleet(sc: Scenario, *, progress: Progress | None = None) -> FleetResult:
    """Simulate a ``scenario.kind = 'fleet'`` scenario; refused before running if unfit."""
    check_engine(sc, FLEET)
    check_fleet_budget(sc)
    setup = build_fleet(sc)
    config = build_sim(sc)
    traj = simulate_fleet(
        setup.fleet, setup.q0, setup.s0, config, params=dict(sc.values), progress=progress
    )
    ring = build_ring(sc)
    metrics = compute_fleet_metrics(traj, ring=ring, mu=setup.fleet.oscillator.mu)
    return FleetResult(sc, traj, metrics, ring)


def write_fleet_outputs(result: FleetResult, out: Path, *, figures: bool = True) -> list[Path]:
    """Write ``fleet.csv``, ``robot_<i>.csv``, ``metrics.json``, ``scenario.json`` (and figures).

    Each CSV has its units sidecar beside it (``fleet.units.json``, ``robot_<i>.units.json``,
    :func:`ringnav.io.timeseries.write_table`), as ``timeseries.csv`` has.

    Locked and staged as :func:`ringnav.runner.write_outputs`: a rerun replaces
    every file of the earlier run, an error leaves the folder as it was.
    """
    traj = result.trajectory
    with locked(out), staged(out, FLEET_FILES) as stage:
        written = write_table(fleet_series(traj, result.ring), stage / "fleet.csv")
        for i in range(traj.n_robots):
            cols = {"t": traj.t, **{k: traj.signals[k][i] for k in FLEET_SIGNALS}}
            written += write_table(cols, stage / f"robot_{i}.csv")
        record = provenance(result.scenario.values)
        metrics = {**result.metrics, "provenance": record}
        (stage / "metrics.json").write_text(dumps(metrics), "utf-8")
        (stage / "scenario.json").write_text(
            dumps({**result.scenario.values, "provenance": record}), "utf-8"
        )
        written += [stage / "metrics.json", stage / "scenario.json"]
        if figures:
            from ringnav.viz.fleet import save_fleet_figures

            written += save_fleet_figures(result, stage)
    return [out / p.name for p in written]


def write_fleet_run_bag(
    result: FleetResult, path: Path, options: BagOptions | None = None
) -> BagSummary:
    """The fleet run as one ROS 2 bag, robot ``i`` under ``/robot_i`` (``ringnav[ros]``).

    :func:`ringnav.io.bag.write_fleet_bag` with each robot's single-run signals, the
    ring and the scenario.
    """
    from ringnav.io.bag import write_fleet_bag

    traj = result.trajectory
    robots = [traj.robot(i).signals for i in range(traj.n_robots)]
    return write_fleet_bag(
        robots, path, ring=result.ring, params=dict(result.scenario.values), options=options
    )
