"""Entry map: from which start positions does the robot reach the ring, and how gently?

Robot starts on a grid over ``[-3 rho, 3 rho]^2`` around the ring centre, with
two headings each: toward the centre, and along the ring in the direction of
circulation. For each start, two references are tracked with the paper's law
(26)-(27): the modified VdP oscillator (14)-(15) started at the robot
(``reference.x0, y0 = robot.x0, y0``), and the fair circle baseline (same
direction, starting at the ring point nearest the robot). Starts exactly at the
centre are the oscillator's equilibrium and are masked for both.

Runs last ``t_final`` = 20 s (the paper's Fig. 2 horizon; about three turns at
mu = 1 rad/s): every run that converges has settled on the ring well before.
A start "fails" when ``time_to_ring`` is undefined (the robot is not within 1 %
of rho for good by the end) or the run diverges.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ringnav.batch.engine import Backend
from ringnav.core.progress import Progress
from ringnav.scenarios.build import build_ring
from ringnav.scenarios.loader import load_scenario
from ringnav.studies.batches import run_members
from ringnav.studies.tables import StudyRun, write_study

HEADINGS = ("toward-centre", "along-ring")
REFERENCES = ("vdp", "circle")
METRICS = ("peak_pos_error", "peak_abs_omega", "peak_abs_v", "time_to_ring")


def entry_map(
    *,
    base: str = "fig2",
    n: int = 41,
    t_final: float = 20.0,
    backend: Backend = "auto",
    progress: Progress | None = None,
) -> dict[str, Any]:
    """Run the map; return the grid, and ``metrics[ref][heading][name]`` arrays ``(n, n)``.

    Also ``status[ref][heading]`` (strings) and ``fails[ref][heading]`` (bool; masked
    starts are False there and True in ``masked``), and the ``scenario`` run from.
    ``progress(done, total)`` counts the runs done.
    """
    sc = load_scenario(base, [f"sim.t_final={t_final}"])
    ring = build_ring(sc)
    cx, cy, rho = ring.cx, ring.cy, ring.rho
    axis = np.linspace(-3.0 * rho, 3.0 * rho, n)
    gx, gy = np.meshgrid(cx + axis, cy + axis)  # rows: y, columns: x
    x0, y0 = gx.ravel(), gy.ravel()
    polar = ring.polar_angle(x0, y0)
    tangent = polar - ring.sign * (np.pi / 2)
    headings = {"toward-centre": polar + np.pi, "along-ring": tangent}
    cols: dict[str, list[Any]] = {k: [] for k in ("robot.x0", "robot.y0", "robot.theta0")}
    cols.update({"reference.kind": [], "reference.x0": [], "reference.y0": []})
    labels: list[tuple[str, str]] = []
    for ref in REFERENCES:
        for h in HEADINGS:
            m = x0.size
            cols["robot.x0"].append(x0)
            cols["robot.y0"].append(y0)
            cols["robot.theta0"].append(headings[h])
            cols["reference.kind"].append(np.full(m, ref, dtype=object))
            cols["reference.x0"].append(x0)
            cols["reference.y0"].append(y0)
            labels.append((ref, h))
    columns = {k: np.concatenate(v) for k, v in cols.items()}
    at_centre = np.hypot(x0 - cx, y0 - cy) <= 1e-9 * rho
    # The circle has no equilibrium at the centre, but a fair comparison masks it too.
    result = run_members(sc, columns, backend=backend, progress=progress)
    size = x0.size
    metrics: dict[str, dict[str, dict[str, np.ndarray]]] = {r: {} for r in REFERENCES}
    status: dict[str, dict[str, np.ndarray]] = {r: {} for r in REFERENCES}
    fails: dict[str, dict[str, np.ndarray]] = {r: {} for r in REFERENCES}
    for j, (ref, h) in enumerate(labels):
        sl = slice(j * size, (j + 1) * size)
        st = np.where(at_centre, "masked", result.status[sl])
        status[ref][h] = st.reshape(n, n)
        metrics[ref][h] = {}
        for name in METRICS:
            v = np.where(at_centre, np.nan, result.column(name)[sl])
            metrics[ref][h][name] = v.reshape(n, n)
        bad = (st == "diverged") | ((st == "ok") & np.isnan(result.column("time_to_ring")[sl]))
        fails[ref][h] = bad.reshape(n, n)
    return {
        "x": cx + axis,
        "y": cy + axis,
        "ring": ring,
        "direction": ring.direction,
        "t_final": t_final,
        "metrics": metrics,
        "status": status,
        "fails": fails,
        "masked": at_centre.reshape(n, n),
        "columns": columns,
        "result": result,
        "labels": labels,
        "base": base,
        "scenario": sc,
    }


def run_study(run: StudyRun) -> list[Path]:
    """``ringnav study entry-map``: data (CSV, units), heatmaps (PNG), ``study.json``."""
    from ringnav.viz.batch_figures import entry_map_figures

    n, t_final = (11, 8.0) if run.quick else (41, 20.0)
    run.log(f"entry-map: {n}x{n} starts x 2 headings x 2 references, t_final = {t_final} s")
    data = entry_map(n=n, t_final=t_final, backend=run.backend, progress=run.progress)
    res = data["result"]
    table = {
        "reference.kind": data["columns"]["reference.kind"].astype(str),
        "heading": np.repeat([h for _, h in data["labels"]], n * n),
        "robot.x0": data["columns"]["robot.x0"],
        "robot.y0": data["columns"]["robot.y0"],
        "robot.theta0": data["columns"]["robot.theta0"],
        **res.columns,
    }
    written = write_study(
        run.out, "entry-map", {"entry_map.csv": table},
        scenarios={data["base"]: data["scenario"].values},
        options={"quick": run.quick, "n": n, "t_final": t_final, "backend": res.backend},
    )  # fmt: skip
    written += entry_map_figures(data, run.out)
    for ref in REFERENCES:
        for h in HEADINGS:
            nf = int(np.sum(data["fails"][ref][h]))
            starts = n * n - int(np.sum(data["masked"]))
            run.log(f"  {ref:6s} {h:13s}: {nf} of {starts} starts fail")
    return written
