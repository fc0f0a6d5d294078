"""The unit of every column and metric ringnav writes: one table, read by every writer.

:data:`UNITS` maps a name to its unit, written as UDUNITS / CF strings (``m``,
``rad/s``, ``m^2``; ``1`` for a dimensionless number or a count, as CF does):

* every time-series column of a run (``timeseries.csv`` / ``.parquet``, the
  columns of :data:`ringnav.sim.SIGNALS` and of the robot runtime's
  :data:`ringnav.runtime.RUNTIME_SIGNALS`) and of ``events.csv``;
* every metric (``metrics.json``, the batch engine's and the sweeps' tables);
* the columns of the study tables (``ringnav study``) and of the benchmark's
  ``runs.csv`` and ``summary.csv``;
* the other columns of a sweep's table (``run``, ``seed``, ``error``) and
  every scenario key a sweep may vary (``robot.x0``, ``controller.ks``, ...),
  in the unit of its entry in ``ringnav scenarios --keys``.

A text-valued column (``status``, ``circulation``, a choice key such as
``controller.sign``) has the unit :data:`TEXT`, the empty string: it is a
category, not a quantity (netCDF variables of text get no ``units`` attribute).

The writers look their columns up with :func:`units_of`, which refuses a name
that is not in the table: a new column or metric needs its unit here first
(``tests/test_units.py`` also checks every declared name).

A column whose unit differs from row to row is split, or has a unit column:
its entry names that column in braces (``"severity": "{severity_unit}"``; see
:func:`unit_column`).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from types import MappingProxyType
from typing import Final

#: The unit of a text-valued column (a category, not a quantity).
TEXT: Final = ""

_SIGNALS = {
    # Standard signals of every closed-loop run (ringnav.sim.trajectory.SIGNALS).
    "t": "s",
    "x": "m",
    "y": "m",
    "theta": "rad",
    "x_r": "m",
    "y_r": "m",
    "theta_r": "rad",
    "v_r": "m/s",
    "omega_r": "rad/s",
    "e1": "m",
    "e2": "m",
    "e3": "rad",
    "v": "m/s",
    "omega": "rad/s",
    "d1": "m/s",
    "d2": "rad/s",
    "V": "m^2",  # (31): e1^2/2 + e2^2/2 + (1 - cos e3)/k2, k2 in rad/m^2
    # The robot runtime's extra signals (ringnav.runtime.loop.RUNTIME_SIGNALS).
    "x_hat": "m",
    "y_hat": "m",
    "theta_hat": "rad",
    "e1_hat": "m",
    "e2_hat": "m",
    "e3_hat": "rad",
    "est_pos_error": "m",
    "est_theta_error": "rad",
    "wheel_cmd_left": "rad/s",
    "wheel_cmd_right": "rad/s",
    "wheel_speed_left": "rad/s",
    "wheel_speed_right": "rad/s",
    "v_true": "m/s",
    "omega_true": "rad/s",
    "estimate_age": "s",
    "watchdog": "1",  # 1 while the watchdog holds the robot, else 0
    "gyro_z": "rad/s",  # mean of the raw gyro samples of the control period
    "wheel_pos_left": "rad",  # wheel angle from the encoder counts
    "wheel_pos_right": "rad",
    # A fleet run's robot_<i>.csv (ringnav.fleet.FLEET_SIGNALS) and fleet.csv
    # (ringnav.fleet.metrics.FLEET_SERIES).
    "lambda": "1",  # the time scaling of the robot's reference
    "v_nom": "m/s",  # the law's inputs before the safety filter
    "omega_nom": "rad/s",
    "filtered": "1",  # 1 where the filter changed the input
    "infeasible": "1",  # 1 where no input in the box keeps every barrier condition
    "heard": "1",  # the weight with which the others hear the robot's phase
    "max_gap_error_deg": "degree",
    "max_ref_gap_error_deg": "degree",
    "filtered_robots": "1",  # (and min_distance, m: with the episode metrics below)
    # events.csv: the time of an event and what it is.
    "kind": TEXT,
}

_METRICS = {
    # ringnav.metrics.METRIC_KEYS
    "peak_abs_v": "m/s",
    "peak_abs_omega": "rad/s",
    "peak_abs_e1": "m",
    "peak_abs_e2": "m",
    "peak_abs_e3": "rad",
    "peak_pos_error": "m",
    "iae_pos_5s": "m s",
    "iae_e3_5s": "rad s",
    "final_abs_e1": "m",
    "final_abs_e2": "m",
    "final_abs_e3": "rad",
    "final_radius_error": "m",
    "time_to_ring": "s",
    "circulation": TEXT,
    "status": TEXT,
    # ringnav.metrics.REFERENCE_METRIC_KEYS (the oscillator alone)
    "peak_v_r": "m/s",
    "peak_abs_omega_r": "rad/s",
    "period": "s",
    # ringnav.estimation.metrics.RUNTIME_METRIC_KEYS (the robot replica)
    "peak_pos_error_5s": "m",
    "peak_abs_e3_5s": "rad",
    "peak_abs_e1_hat": "m",
    "peak_abs_e2_hat": "m",
    "peak_abs_e3_hat": "rad",
    "peak_pos_error_5s_hat": "m",
    "est_pos_error_max": "m",
    "est_pos_error_rms": "m",
    "est_pos_error_final": "m",
    "est_theta_error_max": "rad",
    "est_theta_error_final": "rad",
    "watchdog_stops": "1",
    "watchdog_time": "s",
    "gyro_bias_estimate": "rad/s",
    # ringnav.fleet.batch.EPISODE_METRICS (the fleet kernel: sweeps, `ringnav study fleet`)
    "final_max_gap_error_deg": "degree",
    "time_to_spacing": "s",
    "final_max_ref_gap_error_deg": "degree",
    "min_distance": "m",
    "collisions": "1",
    "filter_activity": "1",
    "filter_infeasible_samples": "1",
    "min_lambda": "1",
    "max_lambda": "1",
    "peak_slowdown_circulating": "m/s",
    "peak_deceleration_circulating": "m/s^2",
    "peak_filter_speed_cut": "m/s",
    # ringnav.studies.fleet's summary table (one row per fleet size)
    "episodes": "1",
    "episodes_run": "1",
    "episodes_with_collision": "1",
    "spacing_within_3_laps": "1",
    "median_time_to_spacing": "s",
    "min_min_distance": "m",
    "diverged": "1",
    # ringnav.metrics.stream.STREAMED_METRICS beyond METRIC_KEYS (batch, sweeps)
    "diverged_at": "s",
    "ultimate_abs_e1": "m",
    "ultimate_abs_sin_e3": "1",
}

_FLEET_REPLICA = {
    # The fleet replica (ringnav.drivers.fleet_run.REPLICA_METRIC_KEYS, ringnav.runtime.fleet):
    # MuJoCo contacts between the bodies of two robots.
    "body_contacts": "1",  # contact onsets, every pair
    "body_contact_time": "s",  # seconds with at least one robot-robot contact
    "robots_touched": "1",  # per robot and period: other robots it touched
    "contact_pairs": "1",  # fleet.csv: pairs in contact during the period
}

_TABLES = {
    # The other columns of a sweep's results table.
    "run": "1",
    "seed": "1",
    "error": TEXT,
}

_FLEET_BASELINES = {
    # ringnav.fleet.baselines.BASELINE_METRIC_KEYS beyond METRIC_KEYS, and the episode
    # columns of `ringnav study fleet-baselines` (ringnav.studies.fleet_baselines);
    # collisions, min_distance, time_to_spacing, final_max_gap_error_deg and
    # filter_activity are the fleet kernel's episode metrics (above).
    "entry_overshoot": "m",
    "peak_slowdown": "m/s",
    "peak_deceleration": "m/s^2",
    "scenario": TEXT,
    "n_robots": "1",
    "start_seed": "1",
    "safety": "1",  # 1: the safety filter on, 0: off
    "method": TEXT,
}

_STUDIES = {
    # The columns of the study tables (`ringnav study`, ringnav.studies) beyond the
    # metrics and scenario keys above, and of `ringnav reproduce`'s phase_scan.csv.
    "heading": TEXT,  # entry-map: the start heading; benchmark: toward, along or away
    "gain": TEXT,  # gains: the gain scaled on this row
    "factor": "1",  # gains: its factor
    "bound_e1": "m",  # disturbance-bound: the bounds implied by the residual set (34)
    "bound_sin_e3": "1",
    "fault": TEXT,  # faults: the fault of the row
    "severity": "{severity_unit}",  # its size, in the unit that column severity_unit gives
    "severity_unit": TEXT,  # the unit of severity on this row (a UDUNITS string)
    "holds_ring": "1",  # 1 when the robot holds the ring over the last 5 s, else 0
    "hold_error": "m",
    "first_stop": "s",
    "stopped_within": "s",
    "phase": "rad",  # phase_scan.csv: the circle's start phase
    "direction": TEXT,  # and its direction
}

_BENCHMARK = {
    # `ringnav benchmark`: runs.csv (one row per method and start: the start of
    # ringnav.benchmark.starts, ringnav.benchmark.metrics.RUN_METRICS) and summary.csv
    # (ringnav.benchmark.report.SUMMARY: a median or max keeps its metric's unit).
    "start": "1",
    "polar_deg": "degree",
    "distance": "1",  # from the ring centre, in multiples of rho; "all" in summary.csv
    "x0": "m",
    "y0": "m",
    "theta0": "rad",
    "success": "1",  # runs.csv: 1 on the ring at the end, else 0; summary.csv: the rate
    "peak_dist_after_reach": "m",
    "effort_v2": "m^2/s",  # integral of v^2 dt
    "effort_omega2": "rad^2/s",
    "tv_v": "m/s",  # total variation of v
    "tv_omega": "rad/s",
    "saturated_s": "s",
    "residual_last_quarter": "m",
    "runs": "1",
    "time_to_ring_median": "s",
    "time_to_ring_max": "s",
    "peak_dist_after_reach_median": "m",
    "peak_dist_after_reach_max": "m",
    "residual_median": "m",
    "residual_max": "m",
    "peak_abs_v_max": "m/s",
    "peak_abs_omega_median": "rad/s",
    "peak_abs_omega_max": "rad/s",
    "effort_v2_median": "m^2/s",
    "effort_omega2_median": "rad^2/s",
    "tv_v_median": "m/s",
    "tv_omega_median": "rad/s",
    "saturated_s_median": "s",
    "saturated_s_max": "s",
    "wrong_direction": "1",
}

_PARAMETERS = {
    # Every scenario key a sweep may vary (ringnav.sweep.spec.SWEEPABLE), in the
    # unit that `ringnav scenarios --keys` states for it.
    "reference.kind": TEXT,
    "reference.mu": "rad/s",
    "reference.eps": "1/(m^2 s)",
    "reference.rho": "m",
    "reference.direction": TEXT,
    "reference.x0": "m",
    "reference.y0": "m",
    "reference.cx": "m",
    "reference.cy": "m",
    "reference.phase": "rad",
    "reference.v_max": "m/s",
    "reference.omega_max": "rad/s",
    "robot.x0": "m",
    "robot.y0": "m",
    "robot.theta0": "rad",
    "controller.k1": "1/s",
    "controller.k2": "rad/m^2",
    "controller.k3": "rad/s",
    "controller.ks": "m/s",
    "controller.sign": TEXT,
    "controller.phi": "m",
    "controller.observer_gain": "1",
    "disturbance.kind": TEXT,
    "disturbance.d1_amplitude": "m/s",
    "disturbance.d1_frequency": "rad/s",
    "disturbance.d1_phase": "rad",
    "disturbance.d2_amplitude": "rad/s",
    "disturbance.d2_frequency": "rad/s",
    "disturbance.d2_phase": "rad",
    "disturbance.hold": "s",
    "disturbance.seed": "1",
    "maneuver.lanes": TEXT,  # a schedule, written as the text `--set` reads back
    "maneuver.lane_change_time": "s",
    "maneuver.exit_angle": "rad",
    "maneuver.exit_after": "s",
    "maneuver.exit_ramp": "m",
    "fleet.n": "1",
    "fleet.start_seed": "1",
    "sim.t_final": "s",
    "sim.dt": "s",
    "sim.max_step": "s",
}


def _merge(*parts: Mapping[str, str]) -> Mapping[str, str]:
    out: dict[str, str] = {}
    for part in parts:
        clash = out.keys() & part.keys()
        if clash:  # pragma: no cover - a programming error caught at import
            raise AssertionError(f"units declared twice: {sorted(clash)}")
        out.update(part)
    return MappingProxyType(out)


#: The unit of every column and metric (read-only).
UNITS: Final[Mapping[str, str]] = _merge(
    _SIGNALS,
    _METRICS,
    _FLEET_REPLICA,
    _TABLES,
    _FLEET_BASELINES,
    _STUDIES,
    _BENCHMARK,
    _PARAMETERS,
)


def unit_column(unit: str) -> str | None:
    """The column that gives each row's unit, for a mixed-unit column's entry; else None.

    A column whose rows hold values of different units (``severity`` of
    ``faults.csv``: a fraction on one row, seconds on the next) has the entry
    ``"{severity_unit}"``: the unit of each row is in the text column ``severity_unit``.
    """
    if unit.startswith("{") and unit.endswith("}"):
        return unit[1:-1]
    return None


def unit_of(name: str) -> str:
    """The unit of ``name``; raises :class:`KeyError` naming the table for an unknown name."""
    try:
        return UNITS[name]
    except KeyError:
        raise KeyError(
            f"{name!r} has no unit: add it to ringnav.core.units before writing it"
        ) from None


def units_of(names: Iterable[str]) -> dict[str, str]:
    """``{name: unit}`` for ``names``, in their order (every name must be in :data:`UNITS`).

    A mixed-unit column needs its unit column among ``names`` (:func:`unit_column`).
    """
    units = {name: unit_of(name) for name in names}
    for name, unit in units.items():
        column = unit_column(unit)
        if column is not None and column not in units:
            raise KeyError(f"{name!r} takes its unit from column {column!r}: write both")
    return units
