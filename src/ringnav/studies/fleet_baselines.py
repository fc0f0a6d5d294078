"""Our fleet against the baselines of docs/FLEET.md (``ringnav study fleet-baselines``).

Every method of :data:`~ringnav.fleet.baselines.METHODS` runs from the same starts,
with the same input limits and the same safety filter, through the same fleet
loop, and is measured by the same :func:`~ringnav.fleet.baselines.baseline_metrics`:

* ``fleet-splay`` for N in :data:`SPLAY_NS` and the start seeds :data:`SEEDS`
  (``fleet.start_seed``), with the scenario's filter on;
* ``fleet-merge`` (its explicit starts: one episode), filter on;
* both bundled scenarios as bundled once more with the filter off, so that the
  collisions column shows what each law does on its own.

Writes ``baselines.csv`` (one row per run) with its units sidecar,
``baselines.md`` (the summary table of docs/FLEET.md: per scenario, filter
setting and method, over the episodes) and ``study.json`` (the provenance).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ringnav.fleet.baselines import (
    BASELINE_METRIC_KEYS,
    METHODS,
    baseline_metrics,
    robot_slowdowns,
    run_method,
)
from ringnav.io.outdir import write_text_atomic
from ringnav.scenarios.build import build_ring, build_sim
from ringnav.scenarios.build_fleet import build_fleet
from ringnav.scenarios.loader import load_scenario
from ringnav.studies.tables import StudyRun, write_study

#: Fleet sizes of the ``fleet-splay`` episodes.
SPLAY_NS: tuple[int, ...] = (3, 5, 8)
#: Start seeds of the ``fleet-splay`` episodes.
SEEDS: tuple[int, ...] = (0, 1)
#: The columns of ``baselines.csv`` before the metrics.
EPISODE_KEYS: tuple[str, ...] = ("scenario", "n_robots", "start_seed", "safety", "method")


@dataclass(frozen=True, slots=True)
class Episode:
    """One fleet start: a bundled scenario with ``--set`` strings."""

    scenario: str
    n: int
    seed: int | None
    safety: bool
    sets: tuple[str, ...]


def episodes(*, quick: bool = False) -> list[Episode]:
    """The episodes of the study (``quick``: N = 3, one seed, merge, 20 s each)."""
    short = ("sim.t_final=20",) if quick else ()
    ns, seeds = ((3,), (0,)) if quick else (SPLAY_NS, SEEDS)
    out = [
        Episode("fleet-splay", n, s, True, (f"fleet.n={n}", f"fleet.start_seed={s}", *short))
        for n in ns
        for s in seeds
    ]
    out.append(Episode("fleet-merge", 5, None, True, short))
    if not quick:
        out.append(Episode("fleet-splay", 5, 3, False, ("fleet.safety=false",)))
        out.append(Episode("fleet-merge", 5, None, False, ("fleet.safety=false",)))
    return out


def run_episode(ep: Episode, methods: Sequence[str] = METHODS) -> list[dict[str, Any]]:
    """One row per method for ``ep`` (the filter of the scenario, on or off, for all)."""
    sc = load_scenario(ep.scenario, ep.sets)
    setup = build_fleet(sc)
    config, ring = build_sim(sc), build_ring(sc)
    rows = []
    for method in methods:
        traj = run_method(
            method, setup.fleet, setup.q0, setup.s0, config, safety=setup.fleet.safety
        )
        m = baseline_metrics(traj, ring=ring, mu=setup.fleet.oscillator.mu)
        seed = -1 if ep.seed is None else ep.seed
        rows.append(
            {"scenario": ep.scenario, "n_robots": ep.n, "start_seed": seed,
             "safety": int(ep.safety), "method": method, **m}
        )  # fmt: skip
    return rows


def merge_slowdowns(
    methods: Sequence[str] = ("ours", "circle-splay"), *, t_final: float | None = None
) -> list[dict[str, Any]]:
    """Per robot of ``fleet-merge`` (filter on and off): its ``peak_slowdown``, m/s.

    Says whom a method slows: robots 0-3 circulate from the start, robot 4 enters.
    """
    rows = []
    for safety in (True, False):
        sets = [] if safety else ["fleet.safety=false"]
        if t_final is not None:
            sets.append(f"sim.t_final={t_final}")
        sc = load_scenario("fleet-merge", sets)
        setup = build_fleet(sc)
        config, ring = build_sim(sc), build_ring(sc)
        for method in methods:
            traj = run_method(
                method, setup.fleet, setup.q0, setup.s0, config, safety=setup.fleet.safety
            )
            slow = robot_slowdowns(traj, ring=ring, mu=setup.fleet.oscillator.mu)
            rows.append({"safety": int(safety), "method": method, "peak_slowdown": slow})
    return rows


def summarize(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per (scenario, safety, method), over the episodes: the table of docs/FLEET.md.

    ``episodes``; ``collisions`` (sum); ``reached`` (episodes whose spacing settled);
    ``median_time_to_spacing`` (over those reached, s); ``min_distance`` (smallest, m);
    the largest ``peak_abs_v``, ``peak_abs_omega``, ``entry_overshoot``,
    ``peak_slowdown`` and ``peak_deceleration``; the mean ``filter_activity``.
    """
    groups: dict[tuple[str, int, str], list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault((r["scenario"], r["safety"], r["method"]), []).append(r)
    out = []
    for (scenario, safety, method), rs in groups.items():

        def col(name: str, rs: list[dict[str, Any]] = rs) -> np.ndarray:
            return np.array([r[name] for r in rs], dtype=np.float64)

        tts = col("time_to_spacing")
        done = tts[np.isfinite(tts)]
        out.append({
            "scenario": scenario, "safety": safety, "method": method, "episodes": len(rs),
            "collisions": int(np.sum(col("collisions"))), "reached": int(done.size),
            "median_time_to_spacing": float(np.median(done)) if done.size else math.nan,
            "min_distance": float(np.min(col("min_distance"))),
            "peak_abs_v": float(np.max(col("peak_abs_v"))),
            "peak_abs_omega": float(np.max(col("peak_abs_omega"))),
            "entry_overshoot": float(np.nanmax(col("entry_overshoot")))
            if np.any(np.isfinite(col("entry_overshoot"))) else math.nan,
            "peak_slowdown": float(np.max(col("peak_slowdown"))),
            "peak_deceleration": float(np.max(col("peak_deceleration"))),
            "filter_activity": float(np.mean(col("filter_activity"))),
        })  # fmt: skip
    return out


#: (column of :func:`summarize`, header of the Markdown table, format).
_MD_COLUMNS: tuple[tuple[str, str, str], ...] = (
    ("scenario", "scenario", "{}"),
    ("safety", "filter", "{}"),
    ("method", "method", "{}"),
    ("collisions", "collisions", "{}"),
    ("min_distance", "min distance, m", "{:.3f}"),
    ("reached", "spaced (+-2 deg)", "{}"),
    ("median_time_to_spacing", "median time to spacing, s", "{:.1f}"),
    ("peak_abs_v", "peak abs v, m/s", "{:.2f}"),
    ("peak_abs_omega", "peak abs omega, rad/s", "{:.2f}"),
    ("entry_overshoot", "entry overshoot, m", "{:.2f}"),
    ("peak_slowdown", "peak slow-down, m/s", "{:.3f}"),
    ("peak_deceleration", "peak deceleration, m/s^2", "{:.3f}"),
    ("filter_activity", "filter activity", "{:.1%}"),
)


def markdown_table(summary: Sequence[dict[str, Any]]) -> str:
    """The summary as a Markdown table (NaN as a dash; ``spaced`` as ``k/n``)."""
    lines = [
        "| " + " | ".join(h for _, h, _ in _MD_COLUMNS) + " |",
        "|" + "---|" * len(_MD_COLUMNS),
    ]
    for s in summary:
        cells = []
        for key, _, fmt in _MD_COLUMNS:
            v = s[key]
            if key == "safety":
                cells.append("on" if v else "off")
            elif key == "reached":
                cells.append(f"{v}/{s['episodes']}")
            elif isinstance(v, float) and math.isnan(v):
                cells.append("-")
            else:
                cells.append(fmt.format(v))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def run_study(run: StudyRun) -> list[Path]:
    """Run every episode and method; write ``baselines.csv`` (and its units),
    ``study.json`` and ``baselines.md`` into ``run.out``.

    ``run.backend`` is unused: fleets run in the fleet loop. ``run.progress(done, total)``
    counts the runs done (each episode runs every method).
    """
    out, quick, log, progress = run.out, run.quick, run.log, run.progress
    rows: list[dict[str, Any]] = []
    eps = episodes(quick=quick)
    total = len(eps) * len(METHODS)
    if progress is not None:
        progress(0, total)
    for i, ep in enumerate(eps):
        log(f"[{i + 1}/{len(eps)}] {ep.scenario} {' '.join(ep.sets)}")
        rows += run_episode(ep)
        if progress is not None:
            progress((i + 1) * len(METHODS), total)
    names = (*EPISODE_KEYS, *BASELINE_METRIC_KEYS)
    scenarios = {
        " ".join((ep.scenario, *ep.sets)): load_scenario(ep.scenario, ep.sets).values for ep in eps
    }
    written = write_study(
        out, "fleet-baselines", {"baselines.csv": {k: [r[k] for r in rows] for k in names}},
        scenarios=scenarios, options={"quick": quick, "methods": list(METHODS)},
    )  # fmt: skip
    command = "ringnav study fleet-baselines" + (" --quick" if quick else "")
    md = (
        f"Produced by `{command} --out OUT`: per scenario, filter and method, over "
        f"{len(eps)} episodes (docs/FLEET.md).\n\n{markdown_table(summarize(rows))}"
    )
    md_path = out / "baselines.md"
    write_text_atomic(md_path, md)
    return [*written, md_path]


__all__ = [
    "EPISODE_KEYS",
    "SEEDS",
    "SPLAY_NS",
    "Episode",
    "episodes",
    "markdown_table",
    "merge_slowdowns",
    "run_episode",
    "run_study",
    "summarize",
]
