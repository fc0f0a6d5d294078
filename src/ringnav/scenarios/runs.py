"""How each engine runs one scenario: the ``run`` of its entry in :mod:`ringnav.scenarios.engines`.

Each function takes a checked scenario and returns its :class:`Outcome`, the
trajectory and its metrics (``metrics.json``); the engine table names which
function runs which engine, so that ``ringnav run``, the explorer and the fleet
driver dispatch through the table and a new engine is one entry. ``kernel``
asks for the compiled path where the engine has one (the single-run kernel of
the sampled engine, the fleet kernel); the others ignore it. The heavy engines
(Filippov's solver, the runtime replica, the fleet replica) are imported when
they run.

An engine that runs many members of one scenario at once (the batch engine,
the fleet kernel's episodes) also has a ``run_batch``
(:class:`BatchRunner`): the sweep chunk's call, each member's metric columns,
``status`` and ``error``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, NamedTuple, Protocol

import numpy as np
from numpy.typing import NDArray

from ringnav.core.errors import ConfigError, MissingExtraError
from ringnav.core.progress import Progress
from ringnav.scenarios.build import (
    build_loop,
    build_reference,
    build_ring,
    build_sim,
    final_ring,
    reference_start,
)
from ringnav.scenarios.loader import Scenario

if TYPE_CHECKING:  # pragma: no cover
    from ringnav.batch.engine import Backend
    from ringnav.fleet.simulate import FleetTrajectory
    from ringnav.sim.trajectory import Trajectory


class Outcome(NamedTuple):
    """What an engine's run gives: the trajectory and its metrics."""

    trajectory: Trajectory | FleetTrajectory
    metrics: dict[str, Any]


class Runner(Protocol):
    """``run(scenario, progress=..., kernel=...) -> Outcome``: one engine's run."""

    def __call__(
        self, sc: Scenario, *, progress: Progress | None = None, kernel: bool = True
    ) -> Outcome: ...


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


def run_sampled(sc: Scenario, *, progress: Progress | None = None, kernel: bool = True) -> Outcome:
    """The sampled-data loop: the single-run kernel when it models the loop, else numpy."""
    from ringnav.dispatch import simulate
    from ringnav.metrics import compute_metrics

    config = build_sim(sc)
    traj = simulate(
        build_loop(sc),
        config,
        params=dict(sc.values),
        progress=progress,
        engine="auto" if kernel else "numpy",
    )
    if traj.metrics is not None:  # streamed over every sample: the series is decimated
        return Outcome(traj, dict(traj.metrics))
    return Outcome(traj, compute_metrics(traj, ring=final_ring(sc)))


def run_filippov(sc: Scenario, *, progress: Progress | None = None, kernel: bool = True) -> Outcome:
    """The exact Filippov solution of the continuous law."""
    from ringnav.metrics import compute_metrics
    from ringnav.sim.filippov import simulate_filippov

    del kernel
    config = build_sim(sc)
    traj = simulate_filippov(build_loop(sc), config, params=dict(sc.values), progress=progress)
    return Outcome(traj, compute_metrics(traj, ring=final_ring(sc)))


def run_replica(sc: Scenario, *, progress: Progress | None = None, kernel: bool = True) -> Outcome:
    """The robot replica through the runtime loop (``plant.kind`` kinematic or mujoco)."""
    from ringnav.estimation.metrics import runtime_metrics
    from ringnav.metrics import compute_metrics
    from ringnav.scenarios.build_robot import run_robot

    del kernel
    build_sim(sc)  # [sim] is checked first, as by every engine
    traj = run_robot(sc, params=dict(sc.values), progress=progress)
    return Outcome(traj, compute_metrics(traj, ring=final_ring(sc)) | runtime_metrics(traj))


def run_portrait(sc: Scenario, *, progress: Progress | None = None, kernel: bool = True) -> Outcome:
    """The oscillator alone (``scenario.kind = 'portrait'``)."""
    from ringnav.metrics import reference_metrics
    from ringnav.sim.reference_only import simulate_reference

    del progress, kernel
    config = build_sim(sc)
    ref = build_reference(sc)
    s0 = reference_start(sc, ref, (0.0, 0.0))
    traj = simulate_reference(ref, s0, config, params=dict(sc.values))
    return Outcome(traj, reference_metrics(traj, ring=final_ring(sc)))


def run_fleet(sc: Scenario, *, progress: Progress | None = None, kernel: bool = True) -> Outcome:
    """A fleet on the ideal plant: the compiled fleet kernel when it models it, else numpy."""
    from ringnav.fleet import simulate_fleet
    from ringnav.fleet.batch import simulate_fleet_compiled
    from ringnav.fleet.metrics import fleet_metrics
    from ringnav.scenarios.build_fleet import build_fleet

    setup = build_fleet(sc)
    args = (setup.fleet, setup.q0, setup.s0, build_sim(sc))
    traj = None
    if kernel:
        traj = simulate_fleet_compiled(*args, params=dict(sc.values), progress=progress)
    if traj is None:
        traj = simulate_fleet(*args, params=dict(sc.values), progress=progress)
    metrics = fleet_metrics(traj, ring=build_ring(sc), mu=setup.fleet.oscillator.mu)
    return Outcome(traj, metrics)


def run_fleet_replica(
    sc: Scenario, *, progress: Progress | None = None, kernel: bool = True
) -> Outcome:
    """A fleet of robot replicas in one MuJoCo world; its metrics add the body contacts."""
    from ringnav.estimation.metrics import runtime_metrics
    from ringnav.fleet.metrics import fleet_metrics
    from ringnav.metrics import compute_metrics
    from ringnav.scenarios.build_fleet_replica import run_fleet_replica as run_world

    del kernel
    run = run_world(sc, params=dict(sc.values), progress=progress)
    ring = build_ring(sc)
    traj = run.trajectory
    metrics = fleet_metrics(traj, ring=ring, mu=sc.config.reference.mu)
    robots = metrics.pop("robots")
    metrics["body_contacts"] = run.contacts
    metrics["body_contact_time"] = run.contact_time
    metrics["robots"] = [
        compute_metrics(run.robot(i), ring=ring) | runtime_metrics(run.robot(i))
        for i in range(len(robots))
    ]
    return Outcome(traj, metrics)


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
