"""Fleets at scale: seeded episodes of the compiled fleet kernel for each fleet size N.

A sweep (:mod:`ringnav.sweep`) of :data:`BASE` (or another fleet scenario) with
``fleet.n`` on a grid and ``episodes`` draws per size: each run is one episode,
its seed the episode's ``fleet.start_seed`` (seeded random starts in the annulus of
the scenario), run by the compiled fleet kernel (:mod:`ringnav.fleet.batch`),
chunk by chunk, in-process, on a LocalCluster (``workers``) or on a Dask
scheduler (``scheduler``); a rerun resumes. An N that does not fit the ring
(``fleet.n`` times the safe distance above the circumference) is refused per
run with the reason and reported as not run.

The summary, per N: episodes run, collisions (pair distance below twice the
robot radius) and episodes with one, the fraction that reaches the spacing
tolerance (every gap within +-2 deg, to the end of the run) within 3 laps
(``3 x 2 pi / mu``), the median time to spacing and the smallest pair distance
over every episode. Runs last 3 laps and 1 s, rounded up to whole seconds.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ringnav.core.errors import ConfigError
from ringnav.core.limits import ceil_count
from ringnav.core.progress import Progress
from ringnav.fleet.batch import Backend
from ringnav.io.outdir import write_text_atomic
from ringnav.scenarios.loader import load_scenario
from ringnav.studies.tables import write_csv, write_record
from ringnav.sweep.spec import GridAxis, SweepSpec

#: The study's base scenario: ``fleet-splay`` (rho = 2 m, starts 0.6-6 m from the centre,
#: ring neighbours, the filter on) with ``reference.eps = 0.15`` (the approach from the far
#: starts takes time proportional to eps) and ``fleet.barrier_rate = 30`` (a crowded ring jams
#: when the filter lets robots close in more slowly than the ring speed); docs/FLEET.md, At scale.
BASE = "fleet-study"
#: The fleet sizes and episodes per size of the full study.
SIZES: tuple[int, ...] = (2, 5, 10, 20, 50)
EPISODES = 10_000
#: Laps within which the spacing tolerance must be reached.
LAPS = 3
#: Root seed of the study's sweep.
SEED = 2026
#: Episodes per sweep chunk (a chunk is one task of a Dask cluster).
CHUNK = 500

#: The columns of ``fleet_study.csv``, one row per fleet size.
SUMMARY_COLUMNS: tuple[str, ...] = (
    "fleet.n",
    "episodes",
    "episodes_run",
    "diverged",
    "collisions",
    "episodes_with_collision",
    "spacing_within_3_laps",
    "median_time_to_spacing",
    "min_min_distance",
)


def horizon(mu: float) -> float:
    """Seconds per episode: ``LAPS`` laps at the phase rate ``mu`` plus 1 s, rounded up."""
    return float(ceil_count("reference.mu", LAPS * 2.0 * math.pi / mu + 1.0))


def study_spec(
    *, episodes: int = EPISODES, sizes: Sequence[int] = SIZES, base: str = BASE
) -> SweepSpec:
    """The study's sweep: ``fleet.n`` over ``sizes``, ``episodes`` seeded episodes each.

    Refused before anything runs (:mod:`ringnav.core.limits`): a size listed twice (its
    episodes would be run and counted twice), more runs than ``RINGNAV_MAX_RUNS``
    (``--episodes``), and an episode too large (:meth:`SweepSpec.check`; a slow
    ``reference.mu`` makes its 3 laps long).
    """
    if episodes < 1:
        raise ConfigError("--episodes", f"must be >= 1, got {episodes}")
    if not sizes or any(n < 1 for n in sizes):
        raise ConfigError("--n", f"must be fleet sizes >= 1, got {list(sizes)}")
    twice = sorted({int(n) for n in sizes if list(sizes).count(n) > 1})
    if twice:  # a size listed twice would run and count its episodes twice
        raise ConfigError(
            "--n", f"lists fleet size {', '.join(map(str, twice))} more than once "
            f"({','.join(map(str, sizes))}); give each size once",
        )  # fmt: skip
    sc = load_scenario(base)
    if sc.config.scenario.kind != "fleet":
        raise ConfigError("--base", f"{base!r} is not a fleet scenario (scenario.kind = 'fleet')")
    mu = sc.config.reference.mu
    t_final = horizon(mu)
    try:  # every episode counted: sizes x episodes runs
        spec = SweepSpec(
            base=base,
            overrides=(f"sim.t_final={t_final!r}",),
            seed=SEED,
            chunk_size=min(CHUNK, episodes),
            grid=(GridAxis(name="fleet.n", values=tuple(int(n) for n in sizes)),),
            n_random=episodes,
        )
    except ConfigError as exc:
        if exc.field not in ("grid", "random.n"):
            raise
        raise ConfigError("--episodes", f"x {len(sizes)} sizes: {exc.detail}") from None
    try:  # the largest episode, before anything runs: its length is the reference's
        spec.check(spec.scenario())
    except ConfigError as exc:
        if exc.field == "fleet.n":  # the largest size of --n that fits the ring
            raise ConfigError(
                "--n", f"{','.join(map(str, sizes))}: its largest fleet that fits the ring, "
                f"{exc.field} {exc.detail.removeprefix('= ')}",
            ) from None  # fmt: skip
        if exc.field != "sim.t_final":
            raise
        raise ConfigError(
            "reference.mu", f"= {mu!r} rad/s makes each episode {LAPS} laps + 1 s = "
            f"{t_final:.3g} s long (sim.t_final): {exc.detail}",
        ) from None  # fmt: skip
    return spec


def summarize(table: Any, sizes: Sequence[int], episodes: int, mu: float) -> dict[str, Any]:
    """The summary columns (:data:`SUMMARY_COLUMNS`) from the sweep's results table."""
    laps = LAPS * 2.0 * math.pi / mu
    n_col = np.asarray(table.column("fleet.n").to_numpy(), dtype=np.float64)
    status = np.asarray(table.column("status").to_numpy(zero_copy_only=False), dtype=str)
    col = {k: np.asarray(table.column(k).to_numpy(), dtype=np.float64)
           for k in ("collisions", "time_to_spacing", "min_distance")}  # fmt: skip
    out: dict[str, list[Any]] = {name: [] for name in SUMMARY_COLUMNS}
    for n in sizes:
        rows = n_col == n
        ran = rows & (status != "invalid")
        ok = rows & (status == "ok")
        tts = col["time_to_spacing"][ok]
        reached = np.isfinite(tts) & (tts <= laps)
        out["fleet.n"].append(int(n))
        out["episodes"].append(int(episodes))
        out["episodes_run"].append(int(ran.sum()))
        out["diverged"].append(int((rows & (status == "diverged")).sum()))
        out["collisions"].append(int(np.nansum(col["collisions"][ran])))
        out["episodes_with_collision"].append(int(np.sum(col["collisions"][ran] > 0)))
        out["spacing_within_3_laps"].append(float(reached.mean()) if ok.any() else math.nan)
        out["median_time_to_spacing"].append(
            float(np.median(tts[np.isfinite(tts)])) if np.isfinite(tts).any() else math.nan
        )
        dmin = col["min_distance"][ran]
        out["min_min_distance"].append(float(np.nanmin(dmin)) if dmin.size else math.nan)
    return out


def markdown(summary: dict[str, Any], reasons: dict[int, str], laps: float) -> str:
    """The summary as a markdown table (an N that does not fit names the reason)."""
    lines = [
        f"| N | episodes run | collisions | episodes with a collision | reach spacing "
        f"(+-2 deg) within {LAPS} laps ({laps:.1f} s) | median time to spacing | "
        "closest pair (m) |",
        "|---|---|---|---|---|---|---|",
    ]
    for i, n in enumerate(summary["fleet.n"]):
        if summary["episodes_run"][i] == 0:
            lines.append(f"| {n} | 0 (does not fit: {reasons.get(n, 'refused')}) | | | | | |")
            continue
        frac, med = summary["spacing_within_3_laps"][i], summary["median_time_to_spacing"][i]
        lines.append(
            f"| {n} | {summary['episodes_run'][i]} | {summary['collisions'][i]} | "
            f"{summary['episodes_with_collision'][i]} | {100 * frac:.2f} % | "
            f"{'-' if math.isnan(med) else f'{med:.1f} s'} | "
            f"{summary['min_min_distance'][i]:.3f} |"
        )
    return "\n".join(lines) + "\n"


def run_study(
    out: Path,
    *,
    episodes: int = EPISODES,
    sizes: Sequence[int] = SIZES,
    base: str = BASE,
    workers: int = 1,
    scheduler: str | None = None,
    backend: Backend = "auto",
    progress: Progress | None = None,
    log: Callable[[str], None] = print,
) -> list[Path]:
    """Run (or resume) the study into ``out``; return the files written.

    The sweep's folder is ``out/sweep`` (``results.parquet``, its chunks);
    ``fleet_study.csv`` (with its units sidecar) and ``fleet_study.md`` are the
    summary, ``study.json`` the provenance.
    """
    from ringnav.sweep.execute import run_sweep

    spec = study_spec(episodes=episodes, sizes=sizes, base=base)  # refused with or without pyarrow
    path = run_sweep(
        spec, out / "sweep", workers=workers, scheduler=scheduler, backend=backend,
        progress=progress, log=log,
    )  # fmt: skip
    import pyarrow.parquet as pq  # the sweep extra, which run_sweep required

    table = pq.read_table(path, columns=["fleet.n", "status", "error", "collisions",
                                         "time_to_spacing", "min_distance"])  # fmt: skip
    mu = spec.scenario().config.reference.mu
    summary = summarize(table, sizes, episodes, mu)
    reasons: dict[int, str] = {}
    n_col = table.column("fleet.n").to_numpy()
    errors = table.column("error").to_numpy(zero_copy_only=False)
    for n in sizes:
        hit = np.flatnonzero((n_col == n) & (errors != ""))
        if hit.size:
            reasons[int(n)] = str(errors[hit[0]])
    tables = write_csv(out / "fleet_study.csv", summary)
    options = {"episodes": episodes, "sizes": [int(n) for n in sizes], "seed": SEED}
    record = write_record(
        out, "fleet", scenarios={base: spec.scenario().values}, tables=tables[:1], options=options
    )
    md_path = out / "fleet_study.md"
    write_text_atomic(md_path, markdown(summary, reasons, LAPS * 2.0 * math.pi / mu))
    return [path, *tables, record, md_path]


__all__ = ["BASE", "SUMMARY_COLUMNS", "run_study", "study_spec", "summarize"]
