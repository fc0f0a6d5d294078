"""Run a scenario and write its outputs: the library call behind ``ringnav run``."""

from __future__ import annotations

import logging
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ringnav.core.errors import ConfigError
from ringnav.core.jsonio import dumps
from ringnav.core.limits import RunEstimate, check_run
from ringnav.core.progress import Progress
from ringnav.core.provenance import provenance
from ringnav.core.units import units_of
from ringnav.io.outdir import locked, staged, write_text_atomic
from ringnav.io.results import RunResult
from ringnav.io.timeseries import (
    FORMATS,
    UNITS_SIDECAR,
    read_timeseries,
    timeseries_columns,
    write_events,
    write_timeseries,
    write_timeseries_parquet,
    write_units,
)
from ringnav.runtime.loop import RUNTIME_SIGNALS
from ringnav.scenarios.build import final_ring
from ringnav.scenarios.engines import check_engine
from ringnav.scenarios.loader import Scenario
from ringnav.sim.trajectory import SIGNALS, Trajectory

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

    The engine's entry in :mod:`ringnav.scenarios.engines` runs it (its ``run``);
    a fleet has its own driver (:func:`ringnav.drivers.fleet_run.run_fleet`).

    Raises :class:`~ringnav.core.errors.ConfigError` before running when the scenario
    sets a key its engine does not model (:mod:`ringnav.scenarios.engines`), or
    when the run would exceed a size limit (:func:`check_budget`).
    """
    engine = check_engine(scenario)
    check_budget(scenario)
    logger.info(
        "%s: the %s engine, %g s at sim.dt = %g",
        scenario.name,
        engine.name,
        scenario.config.sim.t_final,
        scenario.config.sim.dt,
    )
    if engine.run is None or scenario.config.scenario.kind == "fleet":
        raise ConfigError(
            "scenario.kind",
            f"the {engine.name} engine has its own driver (a fleet: "
            "ringnav.drivers.fleet_run.run_fleet)",
        )
    outcome = engine.run(scenario, progress=progress)  # the engine table's run
    assert isinstance(outcome.trajectory, Trajectory)
    return RunResult(scenario, outcome.trajectory, outcome.metrics)


def check_budget(scenario: Scenario) -> RunEstimate:
    """Estimate the run's samples, memory and RK4 steps; refuse it above the limits.

    Nothing is allocated: the estimate uses the scenario's numbers only
    (:mod:`ringnav.core.limits`, ``RINGNAV_MAX_MEMORY`` and ``RINGNAV_MAX_STEPS``).
    """
    cfg = scenario.config
    robot = cfg.plant.kind != "ideal"
    signals = len(SIGNALS) + (len(RUNTIME_SIGNALS) if robot else 0)
    random = cfg.disturbance.kind == "random"
    return check_run(
        t_final=cfg.sim.t_final,
        dt=cfg.sim.dt,
        max_step=cfg.sim.max_step,
        signals=signals,
        calibration_time=cfg.estimator.calibration_time if robot else 0.0,
        hold=cfg.disturbance.hold if random else None,
        record_every=cfg.sim.record_every,
    )


def write_outputs(
    result: RunResult, out: Path, *, figures: bool = True, formats: Sequence[str] = ("csv",)
) -> list[Path]:
    """Write the time series, ``metrics.json``, ``scenario.json`` and figures into ``out``.

    ``formats`` picks the time series files (:data:`ringnav.io.timeseries.FORMATS`):
    ``timeseries.csv`` (default) and/or ``timeseries.parquet`` (needs the
    ``sweep`` extra); ``timeseries.units.json`` gives their columns' units. A run
    with events (``sim.method = "filippov"``) also gets ``events.csv`` and
    ``events.units.json``. ``metrics.json`` holds the metrics, their ``units``
    and the ``provenance`` record; ``scenario.json`` every resolved key and the
    ``provenance`` (:mod:`ringnav.core.provenance`). Every JSON file is strict
    (``null`` for a metric a run has none of, never ``NaN``).

    The folder is locked while written (a second writer is refused), every file
    is written into a staging folder first and renamed into place, and the files
    an earlier run left there (:data:`ringnav.io.outdir.RUN_FILES`) are removed,
    so the folder never mixes two runs (nor a run and a fleet run's ``fleet.csv`` and
    ``robot_<i>.csv``). An error or Ctrl-C leaves it unchanged; an :class:`OSError` (a
    full disk, an I/O fault) names the file it hit (``out/timeseries.csv``).
    """
    unknown = [f for f in formats if f not in FORMATS]
    if unknown or not formats:
        raise ConfigError("--format", f"must name csv and/or parquet, got {list(formats)!r}")
    record = provenance(result.scenario.values)
    with locked(out), staged(out) as stage:
        written = [stage / FORMATS[f] for f in FORMATS if f in formats]
        for path in written:
            if path.suffix == ".parquet":
                write_timeseries_parquet(result.trajectory, path, record)
            else:
                write_timeseries(result.trajectory, path)
        write_units(stage / UNITS_SIDECAR, timeseries_columns(result.trajectory))
        write_text_atomic(stage / "metrics.json", dumps(metrics_document(result, record)))
        write_text_atomic(
            stage / "scenario.json", dumps({**result.scenario.values, "provenance": record})
        )
        written += [stage / UNITS_SIDECAR, stage / "metrics.json", stage / "scenario.json"]
        if result.trajectory.events:
            write_events(result.trajectory, stage / "events.csv")
            write_units(stage / "events.units.json", ("t", "kind"))
            written += [stage / "events.csv", stage / "events.units.json"]
        if figures:
            from ringnav.viz.figures import save_run_figures

            written += save_run_figures(result, stage)
            if "est_pos_error" in result.trajectory.signals:
                from ringnav.viz.estimation import save_estimation_figure

                written.append(save_estimation_figure(result, stage / "estimation.png"))
    return [out / p.name for p in written]


def metrics_document(result: RunResult, record: dict[str, Any] | None = None) -> dict[str, Any]:
    """What ``metrics.json`` holds: the metrics, then ``units`` (of each) and ``provenance``."""
    metrics = dict(result.metrics)
    record = record if record is not None else provenance(result.scenario.values)
    return {**metrics, "units": units_of(metrics), "provenance": record}
