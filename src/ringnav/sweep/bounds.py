"""How big a sweep is, counted before anything is built (:mod:`ringnav.limits`)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from ringnav.limits import VALUE_BYTES, ceil_count, check_run, check_runs, check_table
from ringnav.scenarios.loader import Scenario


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
    columns: Mapping[str, tuple[Any, ...] | None],
    drawn: Mapping[str, tuple[str, tuple[Any, ...]]],
    members: int,
    *,
    random: bool,
) -> None:
    """Refuse a sweep whose runs take too many RK4 steps or whose chunk tables are too big.

    ``columns`` maps each varied field to its values (None: drawn), ``drawn``
    each random field to its ``(dist, args)``, ``members`` is the number of runs
    in a chunk and ``random`` says whether some run draws a random disturbance.
    """

    def worst(key: str, pick: Any) -> Any:
        values = [v for v in (columns.get(key) or ()) if isinstance(v, int | float)]
        return pick([base[key], *values]) if key in columns else base[key]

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
