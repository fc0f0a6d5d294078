"""Run a fleet scenario and write its outputs: the library call behind ``ringnav run`` for fleets.

``scenario.kind = 'fleet'`` scenarios (docs/FLEET.md) run here: the engine check
(:mod:`ringnav.scenarios.engines`), the size estimate, the build with its checks
(:mod:`ringnav.scenarios.build_fleet`), the loop (:func:`ringnav.fleet.simulate_fleet`)
and the metrics (:mod:`ringnav.fleet.metrics`). With ``plant.kind = 'mujoco'`` the
fleet runs on N robot replicas in one MuJoCo world, each with its own sensors,
estimator and runtime (:mod:`ringnav.scenarios.build_fleet_replica`); its metrics
add the physical contacts between robots (:data:`REPLICA_METRIC_KEYS`) and, per
robot, the runtime's metrics.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ringnav.fleet import FLEET_SIGNALS, simulate_fleet
from ringnav.fleet.metrics import fleet_metrics as compute_fleet_metrics
from ringnav.fleet.metrics import fleet_series
from ringnav.io.outdir import RUN_FILES, locked, staged, write_text_atomic
from ringnav.io.timeseries import write_table
from ringnav.jsonio import dumps
from ringnav.limits import RunEstimate, check_run
from ringnav.progress import Progress
from ringnav.provenance import provenance
from ringnav.results import FleetResult
from ringnav.scenarios.build import build_ring, build_sim
from ringnav.scenarios.build_fleet import build_fleet
from ringnav.scenarios.engines import FLEET, FLEET_REPLICA, check_engine
from ringnav.scenarios.loader import Scenario

if TYPE_CHECKING:  # pragma: no cover
    from ringnav.io.bag import BagSummary
    from ringnav.io.options import BagOptions

#: The files a fleet run owns in its folder (a rerun removes the stale ones): a single
#: run's and a fleet run's alike, so neither kind leaves files beside the other's.
FLEET_FILES: tuple[str, ...] = RUN_FILES

#: The fleet replica's metrics beyond the fleet's: contact onsets between the bodies of
#: two robots (MuJoCo contacts, every pair), and the seconds with at least one.
REPLICA_METRIC_KEYS: tuple[str, ...] = ("body_contacts", "body_contact_time")


def _replica(sc: Scenario) -> bool:
    return sc.get("plant.kind") == "mujoco"


def check_fleet_budget(sc: Scenario) -> RunEstimate:
    """The size estimate of a fleet run (every robot's signals), refused above the limits."""
    n = int(sc["fleet.n"])
    if _replica(sc):
        from ringnav.runtime.fleet import FLEET_RUNTIME_SIGNALS

        return check_run(
            t_final=sc["sim.t_final"],
            dt=sc["sim.dt"],
            max_step=sc["plant.timestep"],
            signals=n * (len(FLEET_SIGNALS) + len(FLEET_RUNTIME_SIGNALS) + 1),
        )
    return check_run(
        t_final=sc["sim.t_final"],
        dt=sc["sim.dt"],
        max_step=sc["sim.max_step"],
        signals=n * (len(FLEET_SIGNALS) + 1),
        hold=sc["disturbance.hold"] if sc.get("disturbance.kind") == "random" else None,
    )


def run_fleet(sc: Scenario, *, progress: Progress | None = None) -> FleetResult:
    """Simulate a ``scenario.kind = 'fleet'`` scenario; refused before running if unfit."""
    if _replica(sc):
        return _run_replica(sc, progress)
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


def _run_replica(sc: Scenario, progress: Progress | None) -> FleetResult:
    from ringnav.estimation.metrics import runtime_metrics
    from ringnav.metrics import compute_metrics
    from ringnav.scenarios.build_fleet_replica import run_fleet_replica

    check_engine(sc, FLEET_REPLICA)
    check_fleet_budget(sc)
    run = run_fleet_replica(sc, params=dict(sc.values), progress=progress)
    ring = build_ring(sc)
    traj = run.trajectory
    metrics = compute_fleet_metrics(traj, ring=ring, mu=sc.config.reference.mu)
    robots = metrics.pop("robots")
    metrics["body_contacts"] = run.contacts
    metrics["body_contact_time"] = run.contact_time
    metrics["robots"] = [
        compute_metrics(run.robot(i), ring=ring) | runtime_metrics(run.robot(i))
        for i in range(len(robots))
    ]
    return FleetResult(sc, traj, metrics, ring)


def write_fleet_outputs(result: FleetResult, out: Path, *, figures: bool = True) -> list[Path]:
    """Write ``fleet.csv``, ``robot_<i>.csv``, ``metrics.json``, ``scenario.json`` (and figures).

    Each CSV has its units sidecar beside it (``fleet.units.json``, ``robot_<i>.units.json``,
    :func:`ringnav.io.timeseries.write_table`), as ``timeseries.csv`` has.

    Locked and staged as :func:`ringnav.runner.write_outputs`: a rerun replaces
    every file of the earlier run (a single run's too), an error leaves the folder as
    it was, and an :class:`OSError` (a full disk, an I/O fault) names the file it hit.
    ``ringnav run`` holds the folder's lock from before the fleet runs.
    """
    traj = result.trajectory
    with locked(out), staged(out, FLEET_FILES) as stage:
        series = fleet_series(traj, result.ring)
        extra = [k for k in traj.signals if k not in FLEET_SIGNALS]
        if "robots_touched" in traj.signals:  # the replica: pairs in physical contact
            series["contact_pairs"] = np.sum(traj.signals["robots_touched"], axis=0) / 2.0
        written = write_table(series, stage / "fleet.csv")
        for i in range(traj.n_robots):
            cols = {"t": traj.t, **{k: traj.signals[k][i] for k in (*FLEET_SIGNALS, *extra)}}
            written += write_table(cols, stage / f"robot_{i}.csv")
        record = provenance(result.scenario.values)
        metrics = {**result.metrics, "provenance": record}
        write_text_atomic(stage / "metrics.json", dumps(metrics))
        write_text_atomic(
            stage / "scenario.json", dumps({**result.scenario.values, "provenance": record})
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
