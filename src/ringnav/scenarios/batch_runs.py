"""How an engine runs many members of one scenario: the batch runs of the engine table.

A sweep's chunk (and so the fleet study, which is a sweep) looks up its base's
engine with :func:`~ringnav.scenarios.engines.batch_engine_for` and runs it
through :func:`batch_runner`: the batch engine packs one batch per combination
of the varied ``sim.*`` values, the fleet runs one fleet-kernel episode per
member. An engine without a batch run (one scenario at a time) is refused
naming it, before anything runs.

The batch runs are keyed by the engine's entry here, not stored on it as its
``run`` is: the packer (:mod:`ringnav.scenarios.pack`) checks a batch against
the table, so an entry holding a function that packs would be an import cycle.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
from numpy.typing import NDArray

from ringnav.core.errors import ConfigError, MissingExtraError
from ringnav.scenarios.build import build_sim
from ringnav.scenarios.engines import BATCH, FLEET, Engine
from ringnav.scenarios.loader import Scenario

if TYPE_CHECKING:  # pragma: no cover
    from ringnav.batch.engine import Backend

#: The simulation keys a batch may vary: members are grouped by their values, one
#: kernel call per group (the kernels share ``sim.*`` within a batch).
SIM_KEYS: tuple[str, ...] = ("sim.t_final", "sim.dt", "sim.max_step")


class BatchRunner(Protocol):
    """``run_batch(scenario, columns, seeds, backend=..., threads=...) -> table``.

    Runs member ``i`` of ``scenario`` with ``columns[key][i]`` for each varied key
    (``sim.*`` included) and returns each member's metric columns, ``status`` and
    ``error``; a member the engine refuses is ``invalid`` with the reason.
    ``seeds[i]`` is what the engine draws from when the columns do not say (the
    fleet's ``fleet.start_seed``).
    """

    def __call__(
        self,
        sc: Scenario,
        columns: Mapping[str, Any],
        seeds: NDArray[np.int64],
        *,
        backend: Backend = "auto",
        threads: int | None = None,
    ) -> dict[str, Any]: ...


def run_batch(
    sc: Scenario,
    columns: Mapping[str, Any],
    seeds: NDArray[np.int64],
    *,
    backend: Backend = "auto",
    threads: int | None = None,
) -> dict[str, Any]:
    """The batch engine: one packed batch per combination of the varied ``sim.*`` values
    (a combination the engine refuses, e.g. a ``sim.dt`` that does not divide
    ``sim.t_final``, marks its members invalid)."""
    from ringnav.batch import simulate_batch
    from ringnav.batch.layout import METRICS
    from ringnav.scenarios.pack import pack

    n = len(seeds)  # a random disturbance's seed is the column disturbance.seed
    member = {k: v for k, v in columns.items() if k not in SIM_KEYS}
    swept = [k for k in SIM_KEYS if k in columns]
    if not swept:
        result = simulate_batch(pack(sc, member, n), backend=backend, threads=threads)
        return {**result.table(), "error": np.asarray(result.errors, dtype=str)}
    combos = list(zip(*(np.asarray(columns[k]).tolist() for k in swept), strict=True))
    parts: list[tuple[NDArray[np.intp], dict[str, Any]]] = []
    for combo in dict.fromkeys(combos):
        idx = np.flatnonzero([c == combo for c in combos])
        rows = {k: np.asarray(v)[idx] for k, v in member.items()}
        try:
            group = sc.with_overrides(dict(zip(swept, combo, strict=True)))
            result = simulate_batch(pack(group, rows, idx.size), backend=backend, threads=threads)
        except MissingExtraError:
            raise  # the environment, not this combination: no row is "invalid" for it
        except ConfigError as exc:
            parts.append((idx, {"status": "invalid", "error": str(exc)}))
            continue
        parts.append((idx, {**result.table(), "error": np.asarray(result.errors, dtype=str)}))
    names = [*(m for m in METRICS if m != "circulation"), "circulation", "status", "error"]
    table: dict[str, Any] = {}
    for name in names:
        text = name in ("status", "error", "circulation")
        col = np.full(n, "" if text else np.nan, dtype=object if text else np.float64)
        for idx, part in parts:
            col[idx] = part.get(name, "none" if name == "circulation" else np.nan)
        table[name] = col.astype(str) if text else col
    return table


def run_fleet_batch(
    sc: Scenario,
    columns: Mapping[str, Any],
    seeds: NDArray[np.int64],
    *,
    backend: Backend = "auto",
    threads: int | None = None,
) -> dict[str, Any]:
    """Fleets on the ideal plant: each member one episode of the compiled fleet kernel
    (its ``fleet.start_seed`` is its seed unless that is a column); a member whose
    scenario is refused (a fleet that does not fit the ring) is ``invalid`` with the
    reason. One kernel call per combination of the varied ``sim.*`` values."""
    from ringnav.fleet.batch import EPISODE_METRICS, pack_episode, simulate_episodes
    from ringnav.scenarios.build_fleet import build_fleet

    n = seeds.shape[0]
    table: dict[str, Any] = {name: np.full(n, np.nan) for name in EPISODE_METRICS}
    status = np.full(n, "invalid", dtype=object)
    error = np.full(n, "", dtype=object)
    groups: dict[tuple[Any, ...], list[tuple[int, Any]]] = {}
    configs: dict[tuple[Any, ...], Any] = {}
    for i in range(n):
        sets = {k: np.asarray(v)[i].item() for k, v in columns.items()}
        sets["fleet.n"] = int(sets.get("fleet.n", sc.get("fleet.n")))
        sets["fleet.start_seed"] = int(sets.get("fleet.start_seed", seeds[i]))
        try:
            member = sc.with_overrides(sets)
            setup = build_fleet(member)
            episode = pack_episode(setup.fleet, setup.q0, setup.s0)
            key = tuple(member.get(k) for k in SIM_KEYS)
            configs.setdefault(key, build_sim(member))
        except MissingExtraError:
            raise
        except ConfigError as exc:
            error[i] = str(exc)
            continue
        groups.setdefault(key, []).append((i, episode))
    for key, rows in groups.items():
        idx = np.array([i for i, _ in rows])
        m, st = simulate_episodes(
            [e for _, e in rows], configs[key], threads=threads,
            backend="numpy" if backend == "python" else backend,  # the interpreted source
        )  # fmt: skip
        for j, name in enumerate(EPISODE_METRICS):
            table[name][idx] = m[:, j]
        status[idx] = st
    return {**table, "status": status.astype(str), "error": error.astype(str)}


#: Each engine entry's batch run; an engine not here runs one scenario at a time.
BATCH_RUNS: dict[str, BatchRunner] = {BATCH.name: run_batch, FLEET.name: run_fleet_batch}


def batch_runner(engine: Engine) -> BatchRunner:
    """``engine``'s batch run, or a :class:`~ringnav.core.errors.ConfigError` naming the
    engine when it runs one scenario at a time (raised before anything runs)."""
    run = BATCH_RUNS.get(engine.name)
    if run is None:
        raise ConfigError(
            "scenario.kind", f"the {engine.name} engine runs one scenario at a time, not a batch"
        )
    return run
