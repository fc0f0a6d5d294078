"""Run a scenario and write its outputs: the library call behind ``ringnav run``."""

from __future__ import annotations

import json
import logging
from pathlib import Path

from ringnav.io.outdir import locked, staged
from ringnav.io.timeseries import read_timeseries, write_events, write_timeseries
from ringnav.limits import RunEstimate, check_run
from ringnav.metrics import compute_metrics, jsonable, reference_metrics
from ringnav.progress import Progress
from ringnav.results import RunResult
from ringnav.runtime.loop import RUNTIME_SIGNALS
from ringnav.scenarios.build import (
    build_loop,
    build_reference,
    build_sim,
    final_ring,
    reference_start,
)
from ringnav.scenarios.engines import check_engine
from ringnav.scenarios.loader import Scenario
from ringnav.sim.reference_only import simulate_reference
from ringnav.sim.sampled import simulate
from ringnav.sim.trajectory import SIGNALS

logger = logging.getLogger(__name__)


__all__ = [
    "RunResult",
    "check_budget",
    "final_ring",
    "read_timeseries",
    "run",
    "write_events",
    "write_outputs",
    "write_timeseries",
]


def run(scenario: Scenario, *, progress: Progress | None = None) -> RunResult:
    """Simulate a scenario (closed loop, or the oscillator alone for ``portrait``).

    Raises :class:`~ringnav.errors.ConfigError` before running when the scenario
    sets a key its engine does not model (:mod:`ringnav.scenarios.engines`), or
    when the run would exceed a size limit (:func:`check_budget`).
    """
    engine = check_engine(scenario)
    check_budget(scenario)
    logger.info(
        "%s: the %s engine, %g s at sim.dt = %g",
        scenario.name,
        engine.name,
        scenario["sim.t_final"],
        scenario["sim.dt"],
    )
    ring = final_ring(scenario)
    params = dict(scenario.values)
    config = build_sim(scenario)
    if scenario.config.scenario.kind == "portrait":
        ref = build_reference(scenario)
        s0 = reference_start(scenario, ref, (0.0, 0.0))
        traj = simulate_reference(ref, s0, config, params=params)
        return RunResult(scenario, traj, reference_metrics(traj, ring=ring))
    if scenario.config.plant.kind != "ideal":
        from ringnav.estimation.metrics import runtime_metrics
        from ringnav.scenarios.build_robot import run_robot

        traj = run_robot(scenario, params=params, progress=progress)
        metrics = compute_metrics(traj, ring=ring) | runtime_metrics(traj)
        return RunResult(scenario, traj, metrics)
    loop = build_loop(scenario)
    if config.method == "filippov":
        from ringnav.sim.filippov import simulate_filippov

        traj = simulate_filippov(loop, config, params=params, progress=progress)
    else:
        traj = simulate(loop, config, params=params, progress=progress)
    if traj.metrics is not None:  # streamed over every sample: the series is decimated
        return RunResult(scenario, traj, dict(traj.metrics))
    return RunResult(scenario, traj, compute_metrics(traj, ring=ring))


def check_budget(scenario: Scenario) -> RunEstimate:
    """Estimate the run's samples, memory and RK4 steps; refuse it above the limits.

    Nothing is allocated: the estimate uses the scenario's numbers only
    (:mod:`ringnav.limits`, ``RINGNAV_MAX_MEMORY`` and ``RINGNAV_MAX_STEPS``).
    """
    robot = scenario.get("plant.kind", "ideal") != "ideal"
    signals = len(SIGNALS) + (len(RUNTIME_SIGNALS) if robot else 0)
    random = scenario.get("disturbance.kind") == "random"
    return check_run(
        t_final=scenario["sim.t_final"],
        dt=scenario["sim.dt"],
        max_step=scenario["sim.max_step"],
        signals=signals,
        calibration_time=scenario.get("estimator.calibration_time", 0.0) if robot else 0.0,
        hold=scenario["disturbance.hold"] if random else None,
        record_every=scenario.get("sim.record_every", 1),
    )


def write_outputs(result: RunResult, out: Path, *, figures: bool = True) -> list[Path]:
    """Write ``timeseries.csv``, ``metrics.json``, ``scenario.json`` and figures into ``out``.

    A run with events (``sim.method = "filippov"``) also gets ``events.csv``.

    The folder is locked while written (a second writer is refused), every file
    is written into a staging folder first and renamed into place, and the files
    an earlier run left there (:data:`ringnav.io.outdir.RUN_FILES`) are removed,
    so the folder never mixes two runs. An error or Ctrl-C leaves it unchanged.
    """
    with locked(out), staged(out) as stage:
        write_timeseries(result.trajectory, stage / "timeseries.csv")
        (stage / "metrics.json").write_text(json.dumps(jsonable(result.metrics), indent=2) + "\n")
        (stage / "scenario.json").write_text(json.dumps(result.scenario.values, indent=2) + "\n")
        written = [stage / "timeseries.csv", stage / "metrics.json", stage / "scenario.json"]
        if result.trajectory.events:
            write_events(result.trajectory, stage / "events.csv")
            written.append(stage / "events.csv")
        if figures:
            from ringnav.viz.figures import save_run_figures

            written += save_run_figures(result, stage)
            if "est_pos_error" in result.trajectory.signals:
                from ringnav.viz.estimation import save_estimation_figure

                written.append(save_estimation_figure(result, stage / "estimation.png"))
    return [out / p.name for p in written]
