"""Run a scenario and write its outputs: the library call behind ``ringnav run``."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

from ringnav.io.timeseries import read_timeseries, write_events, write_timeseries
from ringnav.metrics import compute_metrics, jsonable, reference_metrics
from ringnav.results import RunResult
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

Progress = Callable[[int, int], None]


__all__ = [
    "RunResult",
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
    sets a key its engine does not model (:mod:`ringnav.scenarios.engines`).
    """
    check_engine(scenario)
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
    return RunResult(scenario, traj, compute_metrics(traj, ring=ring))


def write_outputs(result: RunResult, out: Path, *, figures: bool = True) -> list[Path]:
    """Write ``timeseries.csv``, ``metrics.json``, ``scenario.json`` and figures into ``out``.

    A run with events (``sim.method = "filippov"``) also gets ``events.csv``.
    """
    out.mkdir(parents=True, exist_ok=True)
    write_timeseries(result.trajectory, out / "timeseries.csv")
    (out / "metrics.json").write_text(json.dumps(jsonable(result.metrics), indent=2) + "\n")
    (out / "scenario.json").write_text(json.dumps(result.scenario.values, indent=2) + "\n")
    written = [out / "timeseries.csv", out / "metrics.json", out / "scenario.json"]
    if result.trajectory.events:
        write_events(result.trajectory, out / "events.csv")
        written.append(out / "events.csv")
    if figures:
        from ringnav.viz.figures import save_run_figures

        written += save_run_figures(result, out)
        if "est_pos_error" in result.trajectory.signals:
            from ringnav.viz.estimation import save_estimation_figure

            written.append(save_estimation_figure(result, out / "estimation.png"))
    return written
