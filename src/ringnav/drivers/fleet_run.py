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

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ringnav.core.errors import require_choice
from ringnav.core.jsonio import dumps
from ringnav.core.limits import RunEstimate, ceil_count, check_agents, check_wait
from ringnav.core.progress import Progress
from ringnav.core.provenance import provenance
from ringnav.fleet import FLEET_SIGNALS, FleetTrajectory
from ringnav.fleet.metrics import fleet_series
from ringnav.fleet.model import ENTRY_LAPS, ENTRY_MAX_STEP, entry_horizon, entry_step
from ringnav.io.outdir import RUN_FILES, locked, staged, write_text_atomic
from ringnav.io.results import FleetResult
from ringnav.io.timeseries import write_table
from ringnav.scenarios.build import build_ring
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
    return sc.config.plant.kind == "mujoco"


#: float64 values per ordered pair of robots alive in one sample of the numpy engine
#: (``ringnav run``, the replica's coordination): the filter's ``(N, N, 2)`` offsets and
#: rows, its ``(N, N)`` distances, bounds and slacks, and their temporaries
#: (:meth:`ringnav.fleet.safety.SafetyFilter.apply`); the starts' distance check.
NUMPY_PAIR_VALUES = 12
#: ... of the compiled kernel (sweeps, the fleet study): its ``(N, N)`` contact flags and
#: the explicit starts' distance check (``N x N x 3`` and temporaries) when an episode is built.
KERNEL_PAIR_VALUES = 4
#: float64 values per unordered pair and sample of the metrics of a recorded fleet run: the
#: pair distances (:func:`ringnav.fleet.metrics.pair_distances`) and their temporaries.
PAIR_SERIES_VALUES = 6
#: float64 values per robot of one episode in a sweep chunk: the kernel's inputs, outputs and
#: scratch, and their stacked copies (:func:`ringnav.fleet.batch.simulate_episodes`).
EPISODE_VALUES_PER_ROBOT = 96


def filter_values(n: int) -> int:
    """float64 values of the numpy filter's exact projection for one robot of ``n``: its
    ``R = n + 3`` rows (n - 1 pairs, the input box), ``1 + R + R (R - 1) / 2`` candidates,
    and their ``candidates x R`` violations twice (:func:`ringnav.fleet.safety.project_polygon`)."""
    rows = n + 3
    candidates = 1 + rows + rows * (rows - 1) // 2
    return 2 * candidates * rows


def start_reach(sc: Scenario) -> float:
    """The farthest a robot's start can be from the ring, m (its reference starts there)."""
    cfg, ring = sc.config.fleet, build_ring(sc)
    if cfg.starts:
        return max(abs(math.hypot(x - ring.cx, y - ring.cy) - ring.rho) for x, y, _ in cfg.starts)
    if cfg.start_region == "annulus" and len(cfg.start_annulus) == 2:
        lo, hi = cfg.start_annulus
        return max(hi - ring.rho, ring.rho - lo)
    if cfg.start_region == "box" and len(cfg.start_box) == 4:
        x0, x1, y0, y1 = cfg.start_box
        far = max(math.hypot(x - ring.cx, y - ring.cy) for x in (x0, x1) for y in (y0, y1))
        return max(far - ring.rho, ring.rho)
    return math.inf  # no start region: the build refuses it


def check_admission(sc: Scenario, n: int | None = None) -> int:
    """Refuse admission (``fleet.hold_gap``) whose arrival predictions cannot end within
    ``RINGNAV_MAX_STEPS``; return the bound on their RK4 steps (0: no admission).

    Each held robot's arrival is predicted once (:meth:`ringnav.fleet.model.Fleet.entry_lead`),
    in :func:`~ringnav.fleet.model.entry_step` steps over
    :func:`~ringnav.fleet.model.entry_horizon` (two laps at ``reference.mu``), from at most
    ``min(hold_gap, start_reach)`` off the ring. A held robot then waits for its slot in the
    run's own samples, so the wait itself ends at ``sim.t_final`` at the latest.
    """
    gap = float(sc.config.fleet.hold_gap)
    if gap <= 0.0:
        return 0
    n = int(sc.config.fleet.n) if n is None else n
    mu, eps = float(sc.config.reference.mu), float(sc.config.reference.eps)
    rho = build_ring(sc).rho
    offset = min(gap, start_reach(sc))
    step = float(entry_step(mu, eps, rho, offset))
    if step >= ENTRY_MAX_STEP:  # the horizon makes it long: a slow reference
        field = "reference.mu"
        what = (
            f"= {mu!r} rad/s: admission predicts each held robot's arrival over "
            f"{ENTRY_LAPS:g} laps ({entry_horizon(mu):.3g} s) in steps of {step:.3g} s, "
            f"for {n} robots"
        )
        hint = "use a larger reference.mu or no admission (fleet.hold_gap = 0)"
    else:
        field = "fleet.hold_gap"
        what = (
            f"= {gap!r} m: admission predicts each held robot's arrival from up to "
            f"{offset:.3g} m off the ring in steps of {step:.3g} s (the oscillator is stiff "
            f"there) over {entry_horizon(mu):.3g} s, for {n} robots"
        )
        hint = "use a smaller fleet.hold_gap or starts nearer the ring"
    steps = n * ceil_count(field, entry_horizon(mu) / step)
    check_wait(field, steps, what, hint)
    return steps


def check_fleet_budget(
    sc: Scenario,
    *,
    kernel: bool = False,
    n: int | None = None,
    t_final: float | None = None,
    dt: float | None = None,
    max_step: float | None = None,
) -> RunEstimate:
    """The size estimate of a fleet run, refused above the limits before anything is built.

    Counted (:func:`ringnav.core.limits.check_agents`): every robot's recorded signals, one
    random disturbance table per robot, the pair terms (``N x N`` working arrays of the
    filter, the numpy filter's projection, the metrics' pair distances) and the work
    ``steps x N^2``; then admission (:func:`check_admission`). ``kernel`` counts an
    episode of the compiled kernel (sweeps, the study: nothing recorded); ``n``,
    ``t_final``, ``dt`` and ``max_step`` replace the scenario's (a sweep's largest run).
    """
    n = int(sc.config.fleet.n) if n is None else n
    t_final = sc.config.sim.t_final if t_final is None else t_final
    dt = sc.config.sim.dt if dt is None else dt
    hold = sc.config.disturbance.hold if sc.config.disturbance.kind == "random" else None
    projection = filter_values(n) if sc.config.fleet.safety and not kernel else 0
    if _replica(sc):
        from ringnav.runtime.fleet import FLEET_RUNTIME_SIGNALS

        est = check_agents(
            robots=n, signals_per_robot=len(FLEET_SIGNALS) + len(FLEET_RUNTIME_SIGNALS) + 1,
            t_final=t_final, dt=dt,
            max_step=sc.config.plant.timestep if max_step is None else max_step,
            pair_values=NUMPY_PAIR_VALUES, pair_series=PAIR_SERIES_VALUES,
            working_values=projection,
        )  # fmt: skip
    else:
        est = check_agents(
            robots=n, signals_per_robot=0 if kernel else len(FLEET_SIGNALS) + 1,
            t_final=t_final, dt=dt,
            max_step=sc.config.sim.max_step if max_step is None else max_step,
            pair_values=KERNEL_PAIR_VALUES if kernel else NUMPY_PAIR_VALUES,
            pair_series=0 if kernel else PAIR_SERIES_VALUES,
            working_values=projection, hold=hold,
        )  # fmt: skip
    check_admission(sc, n)
    return est


#: How :func:`run_fleet` simulates: ``auto`` the compiled fleet kernel when numba is installed
#: and it models the fleet, else the numpy loop; ``numpy`` always the numpy loop.
FLEET_ENGINES: tuple[str, ...] = ("auto", "numpy")


def run_fleet(
    sc: Scenario, *, progress: Progress | None = None, engine: str = "auto"
) -> FleetResult:
    """Simulate a ``scenario.kind = 'fleet'`` scenario; refused before running if unfit.

    ``engine`` (:data:`FLEET_ENGINES`): ``auto`` runs the compiled fleet kernel
    (:func:`ringnav.fleet.batch.simulate_fleet_compiled`, the same signals) whenever
    numba is installed and the kernel models the fleet, as single runs take the batch
    kernel; the metrics are computed from the record either way."""
    require_choice("engine", engine, FLEET_ENGINES)
    entry = check_engine(sc, FLEET_REPLICA if _replica(sc) else FLEET)
    check_fleet_budget(sc)
    assert entry.run is not None
    outcome = entry.run(sc, progress=progress, kernel=engine == "auto")  # the engine table's
    assert isinstance(outcome.trajectory, FleetTrajectory)
    return FleetResult(sc, outcome.trajectory, outcome.metrics, build_ring(sc))


def write_fleet_outputs(result: FleetResult, out: Path, *, figures: bool = True) -> list[Path]:
    """Write ``fleet.csv``, ``robot_<i>.csv``, ``metrics.json``, ``scenario.json`` (and figures).

    Each CSV has its units sidecar beside it (``fleet.units.json``, ``robot_<i>.units.json``,
    :func:`ringnav.io.timeseries.write_table`), as ``timeseries.csv`` has.

    Locked and staged as :func:`ringnav.drivers.runner.write_outputs`: a rerun replaces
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
