"""How the replica copes with the faults a real robot has (``ringnav study faults``).

Runs a robot-replica scenario (``exp6`` by default) once without faults and
then under each fault of :class:`~ringnav.core.faults.Faults` at a few severities,
and reports whether and how well the robot still reaches and holds the ring,
how far the estimator drifts from ground truth, and whether the runtime's
watchdog stopped the robot when the estimate went stale.

"Holds the ring" means the true distance from the ring stays within
``HOLD_TOLERANCE * rho`` over the last ``HOLD_WINDOW`` seconds.

``faults.csv`` gives each fault's ``severity`` in its own unit, named on the same
row by ``severity_unit`` (a UDUNITS string: ``1`` for a fraction or a friction
factor); its units sidecar says so (``"severity": "{severity_unit}"``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ringnav.core.progress import Progress
from ringnav.drivers.runner import run
from ringnav.io.outdir import write_text_atomic
from ringnav.io.results import FaultCase, FaultRow, RunResult
from ringnav.metrics import radius_error
from ringnav.scenarios.loader import Scenario
from ringnav.studies.tables import write_csv, write_record

HOLD_TOLERANCE = 0.05
HOLD_WINDOW = 5.0
#: Faults happen at this time (s) when they are windows.
FAULT_TIME = 6.0
#: The UDUNITS string of a case's unit where its label is a word (a ratio).
_UDUNITS = {"": "1", "fraction": "1", "friction factor": "1"}
#: The columns of ``faults.csv``.
COLUMNS: tuple[str, ...] = (
    "fault",
    "severity",
    "severity_unit",
    "holds_ring",
    "hold_error",
    "time_to_ring",
    "est_pos_error_max",
    "watchdog_stops",
    "watchdog_time",
    "first_stop",
    "stopped_within",
)


def default_cases() -> list[FaultCase]:
    """The faults of the study, three severities each."""
    cases = [FaultCase("none", 0.0, "", {})]

    def add(fault: str, unit: str, values: Sequence[float], make: Callable[[float], dict]) -> None:
        cases.extend(FaultCase(fault, v, unit, make(v)) for v in values)

    add("encoder_dropout", "fraction", (0.1, 0.3, 0.6), lambda v: {"faults.encoder_dropout": v})
    add("gyro_dropout", "fraction", (0.1, 0.5, 0.9), lambda v: {"faults.gyro_dropout": v})
    add("latency", "s", (0.02, 0.05, 0.1), lambda v: {"faults.latency": v})
    add("gyro_bias_drift", "rad/s^2", (0.001, 0.003, 0.01), lambda v: {"faults.gyro_bias_drift": v})
    add("dead_zone", "rad/s", (0.5, 1.5, 3.0), lambda v: {"faults.dead_zone": v})
    add(
        "slip",
        "friction factor",
        (0.3, 0.1, 0.03),
        lambda v: {
            "faults.slip_friction": v,
            "faults.slip_start": FAULT_TIME,
            "faults.slip_duration": 3.0,
        },
    )
    add(
        "stall_left",
        "s",
        (0.2, 0.5, 1.0),
        lambda v: {
            "faults.stall_wheel": "left",
            "faults.stall_start": FAULT_TIME,
            "faults.stall_duration": v,
        },
    )
    add(
        "blackout",
        "s",
        (0.3, 1.0, 2.0),
        lambda v: {"faults.blackout_start": FAULT_TIME, "faults.blackout_duration": v},
    )
    return cases


def evaluate(case: FaultCase, result: RunResult) -> FaultRow:
    """Reduce one run to the study's numbers."""
    tr = result.trajectory
    ring = result.ring
    rerr = radius_error(tr, ring)
    tail = tr.t >= tr.t[-1] - HOLD_WINDOW
    hold = float(np.nanmax(rerr[tail]))
    m = result.metrics
    stops = [e.t for e in tr.events if e.kind == "watchdog_stop"]
    first = stops[0] if stops else math.nan
    within = math.nan
    if stops:
        after = (tr.t >= first) & (np.abs(tr.signals["v_true"]) < 0.01)
        idx = np.flatnonzero(after)
        within = float(tr.t[idx[0]] - first) if idx.size else math.inf
    ttr = m.get("time_to_ring")
    return FaultRow(
        case=case,
        result=result,
        hold_error=hold,
        holds_ring=bool(hold < HOLD_TOLERANCE * ring.rho) and tr.ok,
        time_to_ring=float(ttr) if isinstance(ttr, float) else math.nan,
        est_pos_error_max=float(m["est_pos_error_max"]),
        watchdog_stops=int(m["watchdog_stops"]),
        watchdog_time=float(m["watchdog_time"]),
        first_stop=first,
        stopped_within=within,
    )


def run_fault_study(
    base: Scenario,
    *,
    cases: Sequence[FaultCase] | None = None,
    t_final: float = 20.0,
    log: Callable[[str], None] = print,
    progress: Progress | None = None,
) -> list[FaultRow]:
    """Run ``base`` under every case (shortened to ``t_final`` s).

    ``progress(done, total)`` counts the runs done.
    """
    rows = []
    cases = default_cases() if cases is None else list(cases)
    if progress is not None:
        progress(0, len(cases))
    for i, case in enumerate(cases, 1):
        sc = base.with_overrides({"sim.t_final": t_final, **case.overrides})
        row = evaluate(case, run(sc))
        rows.append(row)
        log(
            f"[{i}/{len(cases)}] {case.fault} {case.severity:g}: hold error "
            f"{100 * row.hold_error:.2f} cm, watchdog stops {row.watchdog_stops}"
        )
        if progress is not None:
            progress(i, len(cases))
    return rows


def fault_table(rows: Sequence[FaultRow]) -> dict[str, list[Any]]:
    """The columns of ``faults.csv`` (:data:`COLUMNS`), one row per case."""
    table: dict[str, list[Any]] = {
        "fault": [r.case.fault for r in rows],
        "severity": [float(r.case.severity) for r in rows],
        "severity_unit": [_UDUNITS.get(r.case.unit, r.case.unit) for r in rows],
        "holds_ring": [int(r.holds_ring) for r in rows],
    }
    for name in COLUMNS[4:]:
        table[name] = [getattr(r, name) for r in rows]
    return table


def write_fault_study(
    rows: Sequence[FaultRow], out: Path, *, options: Mapping[str, Any] | None = None
) -> list[Path]:
    """``faults.csv`` and its units, ``faults.md``, ``study.json``, ``faults.png`` and
    ``watchdog.png`` in ``out``; ``options`` (the command's) go into ``study.json``."""
    out.mkdir(parents=True, exist_ok=True)
    tables = write_csv(out / "faults.csv", fault_table(rows))
    write_text_atomic(out / "faults.md", render_fault_table(rows))
    scenarios = {_label(r.case): r.result.scenario.values for r in rows}
    shown = {"base": rows[0].result.scenario.name, **(options or {})}
    record = write_record(out, "faults", scenarios=scenarios, tables=tables[:1], options=shown)
    from ringnav.viz.faults import save_fault_figure, save_watchdog_figure

    fig = save_fault_figure(rows, out / "faults.png", hold_tolerance=HOLD_TOLERANCE)
    paths = [*tables, out / "faults.md", record, fig]
    blackout = [r for r in rows if r.watchdog_stops > 0]
    if blackout:
        paths.append(save_watchdog_figure(blackout[-1], out / "watchdog.png"))
    return paths


def _label(case: FaultCase) -> str:
    return "none" if case.fault == "none" else f"{case.fault} {case.severity:g}"


def _f(v: float, scale: float = 1.0, digits: int = 3) -> str:
    return "n/a" if not math.isfinite(v) else f"{v * scale:.{digits}g}"


def _stopped(r: FaultRow) -> str:
    if r.watchdog_stops == 0:
        return "-"
    if math.isinf(r.stopped_within):
        return "not before data resumed"
    return _f(r.stopped_within, 1, 2)


def render_fault_table(rows: Sequence[FaultRow]) -> str:
    """The study's markdown table."""
    base = rows[0].result.scenario
    lines = [
        "# Fault study",
        "",
        f"Base scenario `{base.name}`, {rows[0].result.trajectory.t[-1]:g} s per run; window "
        f"faults start at t = {FAULT_TIME:g} s. 'Holds ring': true radius error below "
        f"{HOLD_TOLERANCE:.0%} of rho over the last {HOLD_WINDOW:g} s.",
        "",
        "| fault | severity | holds ring | max radius error, last 5 s [cm] | time to ring [s] "
        "| max estimator error [cm] | watchdog stops | stopped for [s] "
        "| speed < 1 cm/s after [s] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        sev = f"{r.case.severity:g} {r.case.unit}".strip() if r.case.fault != "none" else "-"
        lines.append(
            f"| {r.case.fault} | {sev} | {'yes' if r.holds_ring else 'no'} | "
            f"{_f(r.hold_error, 100)} | {_f(r.time_to_ring)} | {_f(r.est_pos_error_max, 100)} | "
            f"{r.watchdog_stops} | {_f(r.watchdog_time, 1, 2)} | {_stopped(r)} |"
        )
    lines.append("")
    return "\n".join(lines) + "\n"
