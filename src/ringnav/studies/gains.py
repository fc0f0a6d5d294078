"""Gain sensitivity: the metrics when one gain of (26)-(27) is scaled, the others fixed.

Each of k1, k2, k3 and ks is multiplied by factors from 1/4 to 4 (log-spaced)
around the paper's values, on the Fig. 3 closed loop (VdP reference, sinusoidal
disturbance) over 20 s. One run per (gain, factor).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ringnav.batch.engine import Backend
from ringnav.core.progress import Progress
from ringnav.scenarios.loader import load_scenario
from ringnav.studies.batches import run_members
from ringnav.studies.tables import StudyRun, write_study

GAINS = ("k1", "k2", "k3", "ks")
METRIC_NAMES = (
    "peak_abs_v",
    "peak_abs_omega",
    "final_radius_error",
    "time_to_ring",
    "iae_pos_5s",
    "ultimate_abs_e1",
)


def gain_sensitivity(
    *,
    base: str = "fig3",
    n: int = 17,
    t_final: float = 20.0,
    backend: Backend = "auto",
    progress: Progress | None = None,
) -> dict[str, Any]:
    """Run the scan; return ``metrics[gain][name]`` arrays over ``factor``, and the scenario.

    ``progress(done, total)`` counts the runs done.
    """
    sc = load_scenario(base, [f"sim.t_final={t_final}"])
    factor = np.geomspace(0.25, 4.0, n)
    paper = {g: getattr(sc.config.controller, g) for g in GAINS}
    cols: dict[str, list[np.ndarray]] = {f"controller.{g}": [] for g in GAINS}
    for g in GAINS:
        for h in GAINS:
            cols[f"controller.{h}"].append(paper[h] * factor if h == g else np.full(n, paper[h]))
    columns = {k: np.concatenate(v) for k, v in cols.items()}
    res = run_members(sc, columns, backend=backend, progress=progress)
    metrics = {
        g: {name: res.column(name)[i * n : (i + 1) * n] for name in METRIC_NAMES}
        for i, g in enumerate(GAINS)
    }
    table = {
        "gain": np.repeat(GAINS, n),
        "factor": np.tile(factor, len(GAINS)),
        **columns,
        **res.columns,
    }
    return {
        "factor": factor,
        "paper": paper,
        "metrics": metrics,
        "metric_names": METRIC_NAMES,
        "table": table,
        "base": base,
        "scenario": sc,
        "backend": res.backend,
    }


def run_study(run: StudyRun) -> list[Path]:
    """``ringnav study gains``: data (CSV, units), figure (PNG) and ``study.json``."""
    from ringnav.viz.batch_figures import gains_figure

    n, t_final = (5, 6.0) if run.quick else (17, 20.0)
    run.log(f"gains: 4 gains x {n} factors in [1/4, 4], t_final = {t_final} s")
    data = gain_sensitivity(n=n, t_final=t_final, backend=run.backend, progress=run.progress)
    written = write_study(
        run.out, "gains", {"gains.csv": data["table"]},
        scenarios={data["base"]: data["scenario"].values},
        options={"quick": run.quick, "n": n, "t_final": t_final, "backend": data["backend"]},
    )  # fmt: skip
    return [*written, gains_figure(data, run.out)]
