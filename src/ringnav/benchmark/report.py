"""Tables of the entry benchmark: per-run CSV, per-method summary CSV and markdown.

Each CSV has a units sidecar beside it (``runs.units.json``, ``summary.units.json``:
``{column: unit}`` from :mod:`ringnav.core.units`, as ``ringnav run`` writes
``timeseries.units.json``).
"""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ringnav.benchmark.metrics import RUN_METRICS
from ringnav.benchmark.run import BenchmarkResult
from ringnav.core.tables import cell
from ringnav.core.units import units_of
from ringnav.io.outdir import atomic_path, write_text_atomic
from ringnav.io.timeseries import units_path, write_units

#: Summary columns: (column name, metric, statistic, runs used).
SUMMARY: tuple[tuple[str, str, str, str], ...] = (
    ("success", "success", "rate", "all"),
    ("time_to_ring_median", "time_to_ring", "median", "success"),
    ("time_to_ring_max", "time_to_ring", "max", "success"),
    ("peak_dist_after_reach_median", "peak_dist_after_reach", "median", "reached"),
    ("peak_dist_after_reach_max", "peak_dist_after_reach", "max", "reached"),
    ("residual_median", "residual_last_quarter", "median", "all"),
    ("residual_max", "residual_last_quarter", "max", "all"),
    ("peak_abs_v_max", "peak_abs_v", "max", "all"),
    ("peak_abs_omega_median", "peak_abs_omega", "median", "all"),
    ("peak_abs_omega_max", "peak_abs_omega", "max", "all"),
    ("effort_v2_median", "effort_v2", "median", "all"),
    ("effort_omega2_median", "effort_omega2", "median", "all"),
    ("tv_v_median", "tv_v", "median", "all"),
    ("tv_omega_median", "tv_omega", "median", "all"),
    ("saturated_s_median", "saturated_s", "median", "all"),
    ("saturated_s_max", "saturated_s", "max", "all"),
    ("wrong_direction", "circulation", "count", "all"),
)

#: Short headers of the markdown tables.
HEADERS = {
    "success": "success",
    "time_to_ring_median": "t_ring med [s]",
    "time_to_ring_max": "t_ring max [s]",
    "peak_dist_after_reach_median": "overshoot med [m]",
    "peak_dist_after_reach_max": "overshoot max [m]",
    "residual_median": "residual med [m]",
    "residual_max": "residual max [m]",
    "peak_abs_v_max": "max abs v [m/s]",
    "peak_abs_omega_median": "peak abs w med [rad/s]",
    "peak_abs_omega_max": "peak abs w max [rad/s]",
    "effort_v2_median": "int v^2 med",
    "effort_omega2_median": "int w^2 med",
    "tv_v_median": "TV v med",
    "tv_omega_median": "TV w med",
    "saturated_s_median": "sat med [s]",
    "saturated_s_max": "sat max [s]",
    "wrong_direction": "wrong dir",
}


def _stat(values: np.ndarray, stat: str) -> float:
    vals = np.asarray(values, dtype=np.float64)
    vals = vals[np.isfinite(vals)]
    if vals.size == 0:
        return math.nan
    return float(np.median(vals) if stat == "median" else np.max(vals))


def summarize(result: BenchmarkResult, distance: float | None = None) -> list[dict[str, Any]]:
    """One summary row per method, over every start or the starts at one ``distance``."""
    rows = result.start_rows
    dist = np.array([r["distance"] for r in rows], dtype=np.float64)
    sel = np.ones(dist.size, bool) if distance is None else np.isclose(dist, distance)
    want = result.setup.ring.direction
    table = []
    for name, res in result.results.items():
        m = {k: np.asarray(v)[sel] for k, v in res.metrics.items()}
        success = m["success"].astype(bool)
        reached = np.isfinite(m["peak_dist_after_reach"])
        row: dict[str, Any] = {
            "method": name,
            "distance": "all" if distance is None else distance,
            "runs": int(sel.sum()),
        }
        for col, metric, stat, runs in SUMMARY:
            if stat == "rate":
                row[col] = float(np.mean(success))
            elif stat == "count":
                row[col] = int(np.sum(success & (m[metric] != want)))
            else:
                mask = {"all": np.ones_like(success), "success": success, "reached": reached}[runs]
                row[col] = _stat(m[metric][mask], stat)
        table.append(row)
    return table


def write_csv(path: Path, rows: Sequence[dict[str, Any]]) -> list[Path]:
    """A CSV with the keys of the first row as header, and its units sidecar; both paths.

    Every column must have a unit (:func:`~ringnav.core.units.units_of`) before anything
    is written.
    """
    names = list(rows[0])
    units_of(names)
    with atomic_path(path) as tmp, tmp.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=names)
        w.writeheader()
        for row in rows:
            w.writerow({k: _csv(v) for k, v in row.items()})
    write_units(units_path(path), names)
    return [Path(path), units_path(path)]


def _csv(v: Any) -> Any:
    # Six significant digits; NaN as an empty cell (read back as missing); True as 1.
    if isinstance(v, bool | np.bool_):
        return int(v)
    if isinstance(v, float | np.floating):
        return f"{float(v):.6g}" if math.isfinite(float(v)) else ""
    return v


def run_rows(result: BenchmarkResult) -> list[dict[str, Any]]:
    """One row per (method, start) with the start and every metric of the run."""
    rows = []
    starts = result.start_rows
    for name, res in result.results.items():
        for i, start in enumerate(starts):
            row: dict[str, Any] = {"method": name, **start}
            for k in RUN_METRICS:
                val = res.metrics[k][i]
                row[k] = (
                    bool(val)
                    if k == "success"
                    else (str(val) if k == "circulation" else float(val))
                )
            rows.append(row)
    return rows


def markdown_table(rows: Sequence[dict[str, Any]], columns: Sequence[str]) -> str:
    """A GitHub markdown table of ``columns`` of ``rows``."""
    head = "| method | " + " | ".join(HEADERS.get(c, c) for c in columns) + " |"
    sep = "|---|" + "---:|" * len(columns)
    body = [
        "| " + r["method"] + " | " + " | ".join(cell(r[c]) for c in columns) + " |" for r in rows
    ]
    return "\n".join([head, sep, *body])


#: Columns of the per-distance tables.
DISTANCE_COLUMNS = (
    "success",
    "time_to_ring_median",
    "peak_dist_after_reach_max",
    "residual_max",
    "peak_abs_omega_max",
    "effort_omega2_median",
    "tv_omega_median",
    "saturated_s_median",
)


def write_tables(result: BenchmarkResult, out: Path) -> list[Path]:
    """Write ``runs.csv``, ``summary.csv`` (each with its units) and ``summary.md`` into ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    written = write_csv(out / "runs.csv", run_rows(result))
    distances = result.starts.distances
    summary = summarize(result)
    per_distance = [row for d in distances for row in summarize(result, d)]
    written += write_csv(out / "summary.csv", summary + per_distance)
    cfg, s, lim = result.config, result.setup, result.setup.limits
    lines = [
        "# Entry benchmark",
        "",
        f"Plant: {cfg.plant}. Disturbance: {cfg.disturbance}. {len(result.start_rows)} starts "
        f"({result.starts.n_directions} directions x distances "
        f"{', '.join(f'{d:g}' for d in distances)} rho x headings "
        f"{', '.join(result.starts.headings)}), rho = {s.ring.rho:g} m, traffic direction "
        f"{s.ring.direction}. Every run lasts {cfg.t_final:g} s with a "
        f"{cfg.sim.dt * 1e3:g} ms control period. Limits for every method: "
        f"|v| <= {lim.max_v:g} m/s, |omega| <= "
        f"{lim.max_omega:g} rad/s, wheel speed <= {lim.max_wheel_speed} rad/s "
        f"(separation {lim.wheel_separation:g} m, radius {lim.wheel_radius:g} m).",
        "",
        "Success: within 1 % of rho at the end. Time to ring and overshoot "
        "(largest distance from the ring after first reaching it) over the runs "
        "that reach it; residual: largest distance from the ring over the last quarter "
        "of the run; 'wrong dir' counts successful runs circulating against traffic.",
        "",
        "## All starts",
        "",
        markdown_table(summary, [c for c, *_ in SUMMARY]),
        "",
    ]
    for d in distances:
        lines += [
            f"## Starts at {d:g} rho",
            "",
            markdown_table(summarize(result, d), DISTANCE_COLUMNS),
            "",
        ]
    lines += ["## Methods", ""]
    for name, res in result.results.items():
        lines.append(f"- `{name}`: {res.method.label} (simulated in {res.seconds:.1f} s)")
    write_text_atomic(out / "summary.md", "\n".join(lines) + "\n")
    return [*written, out / "summary.md"]
