"""Disturbance bound: the measured ultimate bound against the residual set (34).

The Fig. 3 closed loop (VdP reference, paper gains, ks = 2.5 m/s) is run with
matched disturbances of bound D on both channels, D swept from 0 to 1.5 ks:

* ``sinusoid``: ``d1 = D sin(0.5 t)``, ``d2 = D cos(0.7 t)`` (Fig. 3's shape);
* ``random``: piecewise-constant draws in ``[-D, D]`` held 0.5 s, several seeds.

The measured ultimate bound is the largest ``|e1|`` and ``|sin e3|`` over the
second half of each 40 s run. The residual set of (34),
``(ks - D)|e1| + k1 e1^2 + k3/(2 k2) sin^2 e3 <= D^2 / (2 k2 k3)``, implies

``|e1| <= (-(ks - D) + sqrt((ks - D)^2 + 4 k1 R)) / (2 k1)`` and
``sin^2 e3 <= (2 k2 / k3) (R + max(0, D - ks)^2 / (4 k1))``, with ``R = D^2/(2 k2 k3)``.

The explicit sampled sign chatters with amplitude of order ``ks * dt`` in e1
(module :mod:`ringnav.controllers.law`), so at small D the measured |e1| sits at
that floor, above the continuous-time bound.

For ``ks <= D`` the sliding term no longer dominates and the argument of the
paper (Theorem 2) no longer applies; the figure shows what happens there.

The tables give D as the two amplitudes it sets, ``disturbance.d1_amplitude``
(m/s) and ``disturbance.d2_amplitude`` (rad/s): equal numbers in two units.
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


def implied_bounds(
    D: np.ndarray, k1: float, k2: float, k3: float, ks: float
) -> tuple[np.ndarray, np.ndarray]:
    """The bounds on |e1| and |sin e3| implied by the residual set of (34)."""
    R = D**2 / (2 * k2 * k3)
    b = ks - D
    e1 = (-b + np.sqrt(b**2 + 4 * k1 * R)) / (2 * k1)
    s2 = (2 * k2 / k3) * (R + np.maximum(0.0, D - ks) ** 2 / (4 * k1))
    return e1, np.minimum(1.0, np.sqrt(s2))


def disturbance_bound(
    *,
    base: str = "fig3",
    n_d: int = 31,
    seeds: int = 8,
    t_final: float = 40.0,
    backend: Backend = "auto",
    progress: Progress | None = None,
) -> dict[str, Any]:
    """Run the sweep; return D, measured and implied bounds, and the scenario.

    ``progress(done, total)`` counts the runs done.
    """
    sc = load_scenario(base, [f"sim.t_final={t_final}"])
    law = sc.config.controller
    k1, k2, k3, ks = law.k1, law.k2, law.k3, law.ks
    D = np.linspace(0.0, 1.5 * ks, n_d)
    kinds = ["sinusoid"] * n_d + ["random"] * (n_d * seeds)
    dd = np.concatenate([D, np.repeat(D, seeds)])
    seed_col = np.concatenate([np.zeros(n_d), np.tile(np.arange(seeds), n_d)]).astype(float)
    cols = {
        "disturbance.kind": np.array(kinds, dtype=object),
        "disturbance.d1_amplitude": dd,
        "disturbance.d2_amplitude": dd,
        "disturbance.d1_frequency": np.full(dd.size, 0.5),
        "disturbance.d2_frequency": np.full(dd.size, 0.7),
        "disturbance.d1_phase": np.zeros(dd.size),
        "disturbance.d2_phase": np.full(dd.size, np.pi / 2),
        "disturbance.hold": np.full(dd.size, 0.5),
        "disturbance.seed": seed_col,
    }
    res = run_members(sc, cols, backend=backend, progress=progress)
    e1, s3 = implied_bounds(D, k1, k2, k3, ks)
    measured: dict[str, dict[str, np.ndarray]] = {}
    failed: dict[str, np.ndarray] = {}
    for kind, sl, shape in (
        ("sinusoid", slice(0, n_d), (n_d,)),
        ("random", slice(n_d, None), (n_d, seeds)),
    ):
        measured[kind] = {
            name: res.column(name)[sl].reshape(shape)
            for name in ("ultimate_abs_e1", "ultimate_abs_sin_e3")
        }
        failed[kind] = (res.status[sl] != "ok").reshape(shape)
    return {
        "D": D,
        "ks": ks,
        "gains": (k1, k2, k3, ks),
        "bound_e1": e1,
        "bound_sin_e3": s3,
        "measured": measured,
        "failed": failed,
        "table": {
            "disturbance.kind": np.array(kinds),
            "disturbance.d1_amplitude": dd,  # D, m/s
            "disturbance.d2_amplitude": dd,  # D, rad/s
            "disturbance.seed": seed_col.astype(int),
            **res.columns,
        },
        "t_final": t_final,
        "dt": sc.config.sim.dt,
        "base": base,
        "scenario": sc,
        "backend": res.backend,
    }


def run_study(run: StudyRun) -> list[Path]:
    """``ringnav study disturbance-bound``: data (CSV, units), figure (PNG), ``study.json``."""
    from ringnav.viz.batch_figures import disturbance_bound_figure

    n_d, seeds, t_final = (7, 2, 10.0) if run.quick else (31, 8, 40.0)
    log = run.log
    log(f"disturbance-bound: {n_d} bounds x (1 sinusoid + {seeds} random), t_final = {t_final} s")
    data = disturbance_bound(
        n_d=n_d, seeds=seeds, t_final=t_final, backend=run.backend, progress=run.progress
    )
    bounds = {
        "disturbance.d1_amplitude": data["D"],
        "disturbance.d2_amplitude": data["D"],
        "bound_e1": data["bound_e1"],
        "bound_sin_e3": data["bound_sin_e3"],
    }
    options = {"quick": run.quick, "n_d": n_d, "seeds": seeds, "t_final": t_final}
    options["backend"] = data["backend"]
    written = write_study(
        run.out, "disturbance-bound",
        {"disturbance_bound.csv": data["table"], "disturbance_bound_implied.csv": bounds},
        scenarios={data["base"]: data["scenario"].values}, options=options,
    )  # fmt: skip
    written.append(disturbance_bound_figure(data, run.out))
    ok = data["D"] < data["ks"]
    for kind in ("sinusoid", "random"):
        m = data["measured"][kind]["ultimate_abs_e1"]
        inside = np.all(
            np.nan_to_num(m, nan=np.inf).reshape(len(data["D"]), -1)[ok]
            <= data["bound_e1"][ok, None] + 1e-12,
            axis=1,
        )
        log(
            f"  {kind}: measured |e1| within (34) for {int(np.sum(inside))} of {int(np.sum(ok))}"
            " bounds D < ks"
        )
    return written
