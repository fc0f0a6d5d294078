"""How an engine runs many members of one scenario: the batch runs of the engine table.

A sweep's chunk (and so the fleet study, which is a sweep) and the closed-loop
batch studies (:mod:`ringnav.studies.batches`) look up their base's engine with
:func:`~ringnav.scenarios.engines.batch_engine_for` and run it through
:func:`batch_runner`: the batch engine packs one batch per combination of the
varied ``sim.*`` values, the fleet runs one fleet-kernel episode per member; both
return a :class:`BatchRun`. An engine without a batch run (one scenario at a time)
is refused naming it, before anything runs.

The batch runs are keyed by the engine's entry here, not stored on it as its
``run`` is: the packer (:mod:`ringnav.scenarios.pack`) checks a batch against
the table, so an entry holding a function that packs would be an import cycle.
Each entry (:class:`BatchEntry`) also carries the engine's check of a batch
(``ringnav sweep`` checks its spec with it) and the key a member's seed fills.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Collection, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
from numpy.typing import NDArray

from ringnav.core.errors import ConfigError, MissingExtraError
from ringnav.core.progress import Progress
from ringnav.scenarios.build import build_sim
from ringnav.scenarios.engines import BATCH, FLEET, Engine, check_batch, check_engine
from ringnav.scenarios.loader import Scenario

if TYPE_CHECKING:  # pragma: no cover
    from ringnav.batch.engine import Backend, BatchResult
    from ringnav.references.base import FloatArray

#: The simulation keys a batch may vary: members are grouped by their values, one
#: kernel call per group (the kernels share ``sim.*`` within a batch).
SIM_KEYS: tuple[str, ...] = ("sim.t_final", "sim.dt", "sim.max_step")


@dataclass(frozen=True, slots=True)
class BatchRun:
    """What a batch run returns for its ``N`` members.

    Attributes
    ----------
    columns : dict
        Each metric (``N`` values) and ``status`` (``"ok"``, ``"diverged"``, ``"invalid"``).
    error : array of str (N,)
        Why a member is invalid (``""`` otherwise).
    backend : str
        The kernel that ran (``"numba"``, ``"numpy"``, ...).
    final : array (N, 5) or None
        Each member's final robot pose and reference state (NaN for an invalid one);
        None when the engine does not report it (the fleet).
    """

    columns: dict[str, Any]
    error: NDArray[np.str_]
    backend: str
    final: FloatArray | None = None

    @property
    def status(self) -> NDArray[np.str_]:
        """Each member's status."""
        return np.asarray(self.columns["status"], dtype=str)

    def column(self, name: str) -> NDArray[Any]:
        """One metric for every member."""
        return np.asarray(self.columns[name])

    def table(self) -> dict[str, Any]:
        """The columns of a results table: every metric, ``status`` and ``error``."""
        return {**self.columns, "error": self.error}


class BatchRunner(Protocol):
    """``run_batch(scenario, columns, seeds, backend=..., threads=..., progress=...) -> BatchRun``.

    Runs member ``i`` of ``scenario`` with ``columns[key][i]`` for each varied key
    (``sim.*`` included) and returns each member's metric columns, ``status`` and
    ``error`` (:class:`BatchRun`); a member the engine refuses is ``invalid`` with the
    reason. ``seeds[i]`` is what the engine draws from when the columns do not say (the
    fleet's ``fleet.start_seed``). ``progress(done, total)`` counts the members done.
    """

    def __call__(
        self,
        sc: Scenario,
        columns: Mapping[str, Any],
        seeds: NDArray[np.int64],
        *,
        backend: Backend = "auto",
        threads: int | None = None,
        progress: Progress | None = None,
    ) -> BatchRun: ...


#: A batch run with progress is split into at most this many kernel calls (one step each).
CHUNKS = 20


def _rows(values: Any, rows: slice | NDArray[np.intp]) -> Any:
    # a column is an array or a list (lane schedules are lists of sequences)
    if isinstance(values, np.ndarray):
        return values[rows]
    listed = list(values)
    if isinstance(rows, slice):
        return listed[rows]
    return [listed[i] for i in rows]


def simulate_packed(
    sc: Scenario,
    columns: Mapping[str, Any],
    n: int,
    *,
    backend: Backend = "auto",
    threads: int | None = None,
    progress: Progress | None = None,
    chunks: int = CHUNKS,
) -> BatchResult:
    """``simulate_batch(pack(sc, columns, n))``; with ``progress``, in at most ``chunks``
    calls of rows, one progress step each.

    The members are independent (each is its own closed loop), so the chunks give the
    same metrics, final states and status as one call
    (``tests/studies/test_batch_studies.py``). The whole batch is packed first, so a
    bad value anywhere in a column is refused before any member runs.
    """
    from ringnav.batch import simulate_batch
    from ringnav.batch.engine import BatchResult
    from ringnav.scenarios.pack import pack

    whole = pack(sc, columns, n)
    if progress is None or n == 0:
        return simulate_batch(whole, backend=backend, threads=threads)
    step = max(1, math.ceil(n / max(1, chunks)))
    parts: list[BatchResult] = []
    progress(0, n)
    for start in range(0, n, step):
        rows = slice(start, min(n, start + step))
        part = {k: _rows(v, rows) for k, v in columns.items()}
        packed = pack(sc, part, rows.stop - rows.start)
        parts.append(simulate_batch(packed, backend=backend, threads=threads))
        progress(rows.stop, n)
    return BatchResult(
        metrics=np.concatenate([p.metrics for p in parts]),
        final=np.concatenate([p.final for p in parts]),
        status=np.concatenate([p.status for p in parts]),
        errors=tuple(e for p in parts for e in p.errors),
        backend=parts[0].backend,
    )


def _batch_run(result: BatchResult) -> BatchRun:
    return BatchRun(
        columns=result.table(),
        error=np.asarray(result.errors, dtype=str),
        backend=result.backend,
        final=result.final,
    )


def run_batch(
    sc: Scenario,
    columns: Mapping[str, Any],
    seeds: NDArray[np.int64],
    *,
    backend: Backend = "auto",
    threads: int | None = None,
    progress: Progress | None = None,
) -> BatchRun:
    """The batch engine: one packed batch per combination of the varied ``sim.*`` values
    (a combination the engine refuses, e.g. a ``sim.dt`` that does not divide
    ``sim.t_final``, marks its members invalid). Without a varied ``sim.*`` value a
    refused column raises :class:`~ringnav.core.errors.ConfigError` before anything runs.
    """
    from ringnav.batch.layout import METRICS, N_FINAL

    n = len(seeds)  # a random disturbance's seed is the column disturbance.seed
    member = {k: v for k, v in columns.items() if k not in SIM_KEYS}
    swept = [k for k in SIM_KEYS if k in columns]
    kw: dict[str, Any] = {"backend": backend, "threads": threads}
    if not swept:
        return _batch_run(simulate_packed(sc, member, n, progress=progress, **kw))
    combos = list(zip(*(np.asarray(columns[k]).tolist() for k in swept), strict=True))
    parts: list[tuple[NDArray[np.intp], BatchRun]] = []
    for combo in dict.fromkeys(combos):
        idx = np.flatnonzero([c == combo for c in combos])
        rows = {k: _rows(v, idx) for k, v in member.items()}
        try:
            group = sc.with_overrides(dict(zip(swept, combo, strict=True)))
            parts.append((idx, _batch_run(simulate_packed(group, rows, idx.size, **kw))))
        except MissingExtraError:
            raise  # the environment, not this combination: no row is "invalid" for it
        except ConfigError as exc:
            invalid = {"status": "invalid"}
            parts.append((idx, BatchRun(columns=invalid, error=np.asarray(str(exc)), backend="")))
        if progress is not None:
            progress(sum(i.size for i, _ in parts), n)
    names = [*(m for m in METRICS if m != "circulation"), "circulation", "status"]
    table: dict[str, Any] = {}
    for name in names:
        text = name in ("status", "circulation")
        col = np.full(n, "" if text else np.nan, dtype=object if text else np.float64)
        for idx, part in parts:
            col[idx] = part.columns.get(name, "none" if name == "circulation" else np.nan)
        table[name] = col.astype(str) if text else col
    error = np.full(n, "", dtype=object)
    final = np.full((n, N_FINAL), np.nan)
    for idx, part in parts:
        error[idx] = part.error
        if part.final is not None:
            final[idx] = part.final
    ran = [p.backend for _, p in parts if p.backend]
    return BatchRun(
        columns=table, error=error.astype(str), backend=ran[0] if ran else backend, final=final
    )


def run_fleet_batch(
    sc: Scenario,
    columns: Mapping[str, Any],
    seeds: NDArray[np.int64],
    *,
    backend: Backend = "auto",
    threads: int | None = None,
    progress: Progress | None = None,
) -> BatchRun:
    """Fleets on the ideal plant: each member one episode of the compiled fleet kernel
    (its ``fleet.start_seed`` is its seed unless that is a column); a member whose
    scenario is refused (a fleet that does not fit the ring) is ``invalid`` with the
    reason. One kernel call per combination of the varied ``sim.*`` values."""
    from ringnav.fleet.batch import (
        EPISODE_METRICS,
        pack_episode,
        resolve_backend,
        simulate_episodes,
    )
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
    kernel = "numpy" if backend == "python" else backend  # the interpreted source
    done = n - sum(len(rows) for rows in groups.values())  # the invalid members
    for key, rows in groups.items():
        idx = np.array([i for i, _ in rows])
        m, st = simulate_episodes(
            [e for _, e in rows], configs[key], threads=threads, backend=kernel
        )
        for j, name in enumerate(EPISODE_METRICS):
            table[name][idx] = m[:, j]
        status[idx] = st
        done += idx.size
        if progress is not None:
            progress(done, n)
    return BatchRun(
        columns={**table, "status": status.astype(str)},
        error=error.astype(str),
        backend=resolve_backend(kernel),
    )


#: The keys a batch of fleets may vary besides ``sim.*``: each member is one episode of the
#: compiled fleet kernel (:mod:`ringnav.fleet.batch`). Unless ``fleet.start_seed`` is
#: varied, each member's seed is its start seed.
FLEET_KEYS: tuple[str, ...] = ("fleet.n", "fleet.start_seed")

#: A batch's refusal before it runs: ``check(base, columns)``, ``columns`` mapping each
#: varied key to the values it takes (None: numbers drawn at random).
BatchCheck = Callable[[Scenario, Mapping[str, Collection[Any] | None]], None]


def draws_random(base: Scenario, columns: Mapping[str, Collection[Any] | None]) -> bool:
    """True when some member draws a random disturbance (its ``disturbance.seed`` is used)."""
    kinds = columns.get("disturbance.kind", (base.get("disturbance.kind"),))
    return kinds is None or "random" in kinds


def check_members(base: Scenario, columns: Mapping[str, Collection[Any] | None]) -> None:
    """The batch engine's check (:func:`~ringnav.scenarios.engines.check_batch`), the seed
    of a random disturbance (``disturbance.seed``, one per member) counted as varied."""
    cols = dict(columns)
    if draws_random(base, cols):
        cols.setdefault("disturbance.seed", None)
    check_batch(base, cols)


def check_fleet_members(base: Scenario, columns: Mapping[str, Collection[Any] | None]) -> None:
    """Refuse a batch of fleets that varies a key other than :data:`FLEET_KEYS` and
    ``sim.*``, or whose base the fleet engine refuses."""
    check_engine(base, FLEET, varied=columns)
    for key in columns:
        if key not in (*FLEET_KEYS, *SIM_KEYS):
            raise ConfigError(
                key, f"cannot vary in a sweep of fleets; a fleet sweep varies "
                f"{', '.join((*FLEET_KEYS, *SIM_KEYS))}",
            )  # fmt: skip


@dataclass(frozen=True, slots=True, kw_only=True)
class BatchEntry:
    """How an engine of the table runs a batch.

    Parameters
    ----------
    run : BatchRunner
        Runs the members (:class:`BatchRunner`).
    check : BatchCheck
        Refuses a batch the engine cannot run as asked, before it runs.
    seed_key : str or None
        The key a member's seed fills unless a column gives it (the fleet's
        ``fleet.start_seed``); None when the seed is a column (the batch engine's
        random disturbance draws from the column ``disturbance.seed``).
    """

    run: BatchRunner
    check: BatchCheck
    seed_key: str | None = None


#: Each engine entry's batch run; an engine not here runs one scenario at a time.
BATCH_RUNS: dict[str, BatchEntry] = {
    BATCH.name: BatchEntry(run=run_batch, check=check_members),
    FLEET.name: BatchEntry(
        run=run_fleet_batch, check=check_fleet_members, seed_key="fleet.start_seed"
    ),
}


def batch_entry(engine: Engine) -> BatchEntry:
    """``engine``'s batch entry, or a :class:`~ringnav.core.errors.ConfigError` naming the
    engine when it runs one scenario at a time (raised before anything runs)."""
    entry = BATCH_RUNS.get(engine.name)
    if entry is None:
        raise ConfigError(
            "scenario.kind", f"the {engine.name} engine runs one scenario at a time, not a batch"
        )
    return entry


def batch_runner(engine: Engine) -> BatchRunner:
    """``engine``'s batch run (:func:`batch_entry`)."""
    return batch_entry(engine).run
