"""Run a scenario and write its outputs: the library call behind ``ringnav run``."""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ringnav.metrics import compute_metrics, jsonable, reference_metrics
from ringnav.scenarios.build import build_loop, build_reference, build_sim, reference_start
from ringnav.scenarios.engines import check_engine
from ringnav.scenarios.loader import Scenario
from ringnav.sim.reference_only import simulate_reference
from ringnav.sim.sampled import simulate
from ringnav.sim.trajectory import SIGNALS, Trajectory

Progress = Callable[[int, int], None]


@dataclass(frozen=True)
class RunResult:
    """A scenario's trajectory and metrics."""

    scenario: Scenario
    trajectory: Trajectory
    metrics: dict[str, Any]

    @property
    def ring(self) -> tuple[float, float, float]:
        """``(cx, cy, rho)`` of the ring (the last lane after lane changes)."""
        return final_ring(self.scenario)


def final_ring(sc: Scenario) -> tuple[float, float, float]:
    """Centre and radius of the ring the run should end on."""
    lanes = sc.get("maneuver.lanes") or ()
    rho = lanes[-1][1] if lanes else sc["reference.rho"]
    return (sc["reference.cx"], sc["reference.cy"], rho)


def run(scenario: Scenario, *, progress: Progress | None = None) -> RunResult:
    """Simulate a scenario (closed loop, or the oscillator alone for ``portrait``).

    Raises :class:`~ringnav.errors.ConfigError` before running when the scenario
    sets a key its engine does not model (:mod:`ringnav.scenarios.engines`).
    """
    check_engine(scenario)
    cx, cy, rho = final_ring(scenario)
    params = dict(scenario.values)
    config = build_sim(scenario)
    if scenario["scenario.kind"] == "portrait":
        ref = build_reference(scenario)
        s0 = reference_start(scenario, ref, (0.0, 0.0))
        traj = simulate_reference(ref, s0, config, params=params)
        return RunResult(scenario, traj, reference_metrics(traj, cx=cx, cy=cy, rho=rho))
    if scenario["plant.kind"] != "ideal":
        from ringnav.estimation.metrics import runtime_metrics
        from ringnav.scenarios.build_robot import run_robot

        traj = run_robot(scenario, params=params, progress=progress)
        metrics = compute_metrics(traj, cx=cx, cy=cy, rho=rho) | runtime_metrics(traj)
        return RunResult(scenario, traj, metrics)
    loop = build_loop(scenario)
    if config.method == "filippov":
        from ringnav.sim.filippov import simulate_filippov

        traj = simulate_filippov(loop, config, params=params, progress=progress)
    else:
        traj = simulate(loop, config, params=params, progress=progress)
    return RunResult(scenario, traj, compute_metrics(traj, cx=cx, cy=cy, rho=rho))


def write_timeseries(traj: Trajectory, path: Path) -> None:
    """CSV with a header row and one row per sample; floats round-trip exactly (%.17g)."""
    # SIGNALS first, in their order; extra signals (e.g. the runtime's estimate) after.
    names = [n for n in SIGNALS if n in traj.signals]
    names += [n for n in traj.signals if n not in SIGNALS]
    data = np.column_stack([np.asarray(traj.signals[n], dtype=np.float64) for n in names])
    np.savetxt(path, data, delimiter=",", header=",".join(names), comments="", fmt="%.17g")


def read_timeseries(path: Path) -> dict[str, np.ndarray]:
    """Read a ``timeseries.csv`` back into columns."""
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    names = Path(path).read_text("utf-8").splitlines()[0].split(",")
    return {n: data[:, i] for i, n in enumerate(names)}


def write_events(traj: Trajectory, path: Path) -> None:
    """CSV ``t,kind`` of a run's discrete events (e.g. the Filippov engine's surface events)."""
    lines = ["t,kind", *(f"{ev.t:.17g},{ev.kind}" for ev in traj.events)]
    path.write_text("\n".join(lines) + "\n", "utf-8")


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
