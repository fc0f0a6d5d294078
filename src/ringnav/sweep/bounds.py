"""How big a sweep is, counted before anything is built (:mod:`ringnav.core.limits`)."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any

from ringnav.core.limits import (
    VALUE_BYTES,
    ceil_count,
    check_memory,
    check_run,
    check_runs,
    check_table,
    human_bytes,
)
from ringnav.scenarios.build import build_ring
from ringnav.scenarios.loader import Scenario

#: Each varied key's values (``None``: drawn).
Columns = Mapping[str, tuple[Any, ...] | None]
#: Each drawn key's ``(dist, args)``.
Drawn = Mapping[str, tuple[str, tuple[Any, ...]]]


def check_run_count(grid: Mapping[str, Any], n_random: Any) -> None:
    """Refuse a spec of more runs than ``RINGNAV_MAX_RUNS``, from its raw tables.

    ``grid`` is the flattened ``[grid]`` table, ``n_random`` the raw
    ``random.n``. Counted with Python ints before any axis is built, so a huge
    ``num`` allocates nothing; malformed entries are left for the parser to
    report. The error names the largest factor.
    """
    sizes: dict[str, int] = {}
    for name, v in grid.items():
        if not isinstance(v, Mapping):
            continue
        if "values" in v and isinstance(v["values"], list):
            sizes[f"grid.{name}.values"] = len(v["values"])
        elif _count(v.get("num")):
            sizes[f"grid.{name}.num"] = v["num"]
    if _count(n_random):
        sizes["random.n"] = n_random
    if sizes:
        check_runs(max(sizes, key=lambda k: sizes[k]), math.prod(sizes.values()))


def _count(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool) and v >= 1


def check_sweep_budget(
    base: Scenario,
    columns: Columns,
    drawn: Drawn,
    members: int,
    *,
    random: bool,
) -> None:
    """Refuse a sweep whose runs take too many RK4 steps or whose chunk tables are too big.

    ``columns`` maps each varied field to its values (None: drawn), ``drawn``
    each random field to its ``(dist, args)``, ``members`` is the number of runs
    in a chunk and ``random`` says whether some run draws a random disturbance.
    """

    worst = _worst(base, columns, {})
    # Swept sim keys: the longest run at the shortest period and step bounds the work.
    t_final = worst("sim.t_final", max)
    check_run(
        t_final=t_final, dt=worst("sim.dt", min), max_step=worst("sim.max_step", min), signals=0
    )
    if not random:
        return
    holds = columns.get("disturbance.hold", (base.get("disturbance.hold"),))
    if holds is None:  # drawn: the smallest value its distribution allows
        dist, args = drawn["disturbance.hold"]
        holds = (args[0],) if dist in ("uniform", "loguniform") else ()
    positive = [h for h in holds if isinstance(h, int | float) and h > 0]
    if not positive:
        return
    hold = min(positive)
    rows = ceil_count("disturbance.hold", t_final / hold) + 1
    check_table(
        "disturbance.hold",
        members * rows * 2 * VALUE_BYTES,
        f"{hold!r} s over {t_final!r} s for the {members} runs of a chunk",
        "use a longer disturbance.hold or a smaller sweep.chunk_size",
    )


def _worst(base: Scenario, columns: Columns, drawn: Drawn) -> Callable[[str, Any], Any]:
    """``worst(key, pick)``: the value of ``key`` that makes a run of the sweep largest
    (``pick``: max or min) over the base's, the grid's or a choice's values and, for a
    drawn key, the end of its range."""

    def worst(key: str, pick: Any) -> Any:
        if key not in columns:
            return base[key]
        values = [v for v in (columns.get(key) or ()) if isinstance(v, int | float)]
        if columns.get(key) is None and key in drawn:
            dist, args = drawn[key]
            if dist in ("uniform", "loguniform"):
                values = [args[1] if pick is max else args[0]]
            elif dist == "normal":  # six standard deviations out
                values = [args[0] + 6.0 * args[1] if pick is max else args[0] - 6.0 * args[1]]
        return pick([base[key], *values])

    return worst


def check_fleet_sweep_budget(
    base: Scenario,
    columns: Columns,
    drawn: Drawn,
    members: int,
) -> None:
    """Refuse a fleet sweep (each run one episode of the compiled kernel) that is too large.

    Its largest episode (the largest ``fleet.n``, the longest ``sim.t_final`` at the
    shortest ``sim.dt`` and ``sim.max_step``) is counted as a fleet run is
    (:func:`ringnav.drivers.fleet_run.check_fleet_budget`: the work ``steps x N^2``, the pair terms,
    one random table per robot, admission), and a chunk's ``members`` episodes (their
    inputs, outputs and random tables) against ``RINGNAV_MAX_MEMORY``; the run count is
    checked with the spec.
    """
    from ringnav.drivers.fleet_run import EPISODE_VALUES_PER_ROBOT, check_fleet_budget

    worst = _worst(base, columns, drawn)
    n = max(1, math.ceil(worst("fleet.n", max)))
    # A larger fleet than fits the ring is refused per run before it is built (invalid).
    cfg = base.config.fleet
    n = min(n, max(1, int(2.0 * math.pi * build_ring(base).rho // cfg.safe_distance)))
    est = check_fleet_budget(
        base,
        kernel=True,
        n=n,
        t_final=worst("sim.t_final", max),
        dt=worst("sim.dt", min),
        max_step=worst("sim.max_step", min),
    )
    episode = n * EPISODE_VALUES_PER_ROBOT * VALUE_BYTES + est.table_bytes
    check_memory(
        "sweep.chunk_size",
        members * episode + est.pair_bytes,
        f"the {members} episodes of a chunk ({n} robots, {human_bytes(episode)} each: the "
        "kernel's inputs, outputs and random tables)",
        "use a smaller sweep.chunk_size or fewer robots",
    )
