"""One chunk of a sweep: pack its rows, run the batch engine, return a table."""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ringnav.batch import simulate_batch
from ringnav.batch.engine import Backend
from ringnav.batch.layout import METRICS
from ringnav.core.errors import ConfigError, MissingExtraError
from ringnav.io.outdir import atomic_path, write_text_atomic
from ringnav.io.parquet import arrow_table
from ringnav.scenarios.loader import Scenario
from ringnav.scenarios.pack import pack
from ringnav.sweep.spec import SIM_KEYS, SweepSpec, is_fleet, table_column


def chunk_path(out: Path, c: int) -> Path:
    """Where chunk ``c`` is stored."""
    return out / "chunks" / f"chunk-{c:05d}.parquet"


def checksum_path(chunk: Path) -> Path:
    """The checksum file of a chunk (``sha256sum`` format: ``HEX  NAME``)."""
    return chunk.with_suffix(".sha256")


def sha256_file(path: Path) -> str:
    """The SHA-256 of a file's bytes, hex."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def write_chunk(columns: dict[str, Any], path: Path) -> None:
    """Write a chunk's table and its checksum, each atomically (temporary name + rename).

    The Parquet file lands first, its checksum second: a chunk interrupted in
    between has no checksum and is run again by a resume.
    """
    import pyarrow.parquet as pq

    with atomic_path(path) as tmp:
        pq.write_table(arrow_table(columns), tmp)  # every column with its unit
        digest = sha256_file(tmp)
    write_text_atomic(checksum_path(path), f"{digest}  {path.name}\n")


def verify_chunk(spec: SweepSpec, out: Path, c: int) -> str | None:
    """Why chunk ``c`` in ``out`` cannot be trusted, or None when it is whole and this chunk's.

    Checks, in order: the file exists, its checksum file names it and matches its
    bytes (a truncated or replaced file fails here), it reads as Parquet, and its
    ``run`` column is exactly this chunk's run ids (a copy of another chunk fails
    here, even with its checksum copied too).
    """
    import pyarrow.parquet as pq

    path = chunk_path(out, c)
    if not path.is_file():
        return "missing"
    try:
        recorded = checksum_path(path).read_text("utf-8").split()
    except (OSError, UnicodeDecodeError):
        return "has no checksum file"
    if len(recorded) != 2 or recorded[1] != path.name:
        return "has a checksum file of another chunk"
    if recorded[0] != sha256_file(path):
        return "does not match its checksum (truncated or changed)"
    try:
        runs = pq.read_table(path, columns=["run"]).column("run").to_numpy()
    except Exception as exc:  # pyarrow raises several types for a damaged file
        return f"is not a readable chunk ({type(exc).__name__})"
    start, stop = chunk_bounds(spec, c)
    if runs.shape != (stop - start,) or not np.array_equal(runs, np.arange(start, stop)):
        got = f"{runs[0]}..{runs[-1]}" if runs.size else "none"
        return f"holds runs {got}, expected {start}..{stop - 1}"
    return None


def chunk_bounds(spec: SweepSpec, c: int) -> tuple[int, int]:
    """First and one-past-last run index of chunk ``c``."""
    start = c * spec.chunk_size
    return start, min(spec.size, start + spec.chunk_size)


def run_chunk(
    spec: SweepSpec,
    c: int,
    backend: Backend = "auto",
    threads: int | None = None,
    base: Scenario | None = None,
) -> dict[str, Any]:
    """Simulate chunk ``c`` and return its columns.

    The columns are ``run``, every varied field, ``seed``, every metric,
    ``status`` and ``error``.

    A pure function of ``(spec, c)``: any worker gives the same numbers. ``base``
    is ``spec.scenario()`` resolved by the caller (so workers need no files).
    """
    start, stop = chunk_bounds(spec, c)
    cols, seeds = spec.rows(start, stop)
    member = {k: v for k, v in cols.items() if k not in SIM_KEYS}
    base = base if base is not None else spec.scenario()
    if "disturbance.seed" not in member and spec.seeds_matter(base):
        member["disturbance.seed"] = seeds
    out: dict[str, Any] = {"run": np.arange(start, stop, dtype=np.int64)}
    out.update({k: table_column(k, v) for k, v in cols.items()})
    out["seed"] = seeds
    if is_fleet(base):
        out.update(_simulate_fleets(base, cols, seeds, backend, threads))
        return out
    out.update(_simulate_groups(base, cols, member, stop - start, backend, threads))
    return out


def _simulate_fleets(
    base: Scenario,
    cols: dict[str, Any],
    seeds: NDArray[np.int64],
    backend: Backend,
    threads: int | None,
) -> dict[str, Any]:
    """The fleet metric, status and error columns: each run one episode of the compiled
    fleet kernel (its seed is ``fleet.start_seed`` unless that is varied); a run whose
    scenario is refused (a fleet that does not fit the ring) is ``invalid`` with the reason.
    One kernel call per combination of the swept ``sim.*`` values."""
    from ringnav.fleet.batch import EPISODE_METRICS, pack_episode, simulate_episodes
    from ringnav.scenarios.build import build_sim
    from ringnav.scenarios.build_fleet import build_fleet

    n = seeds.shape[0]
    table: dict[str, Any] = {name: np.full(n, np.nan) for name in EPISODE_METRICS}
    status = np.full(n, "invalid", dtype=object)
    error = np.full(n, "", dtype=object)
    groups: dict[tuple[Any, ...], list[tuple[int, Any]]] = {}
    configs: dict[tuple[Any, ...], Any] = {}
    for i in range(n):
        sets = {k: np.asarray(v)[i].item() for k, v in cols.items()}
        sets["fleet.n"] = int(sets.get("fleet.n", base.get("fleet.n")))
        sets["fleet.start_seed"] = int(sets.get("fleet.start_seed", seeds[i]))
        if base.get("disturbance.kind") == "random":
            sets.setdefault("disturbance.seed", int(seeds[i]))
        try:
            sc = base.with_overrides(sets)
            setup = build_fleet(sc)
            episode = pack_episode(setup.fleet, setup.q0, setup.s0)
            key = tuple(sc.get(k) for k in SIM_KEYS)
            configs.setdefault(key, build_sim(sc))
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


def _simulate_groups(
    base: Scenario,
    cols: dict[str, Any],
    member: dict[str, Any],
    n: int,
    backend: Backend,
    threads: int | None,
) -> dict[str, Any]:
    """The metric, status and error columns of ``n`` runs: one batch per combination of the
    swept ``sim.*`` values (a combination the engine refuses marks its runs invalid)."""
    swept = [k for k in SIM_KEYS if k in cols]
    if not swept:
        result = simulate_batch(pack(base, member, n), backend=backend, threads=threads)
        return {**result.table(), "error": np.asarray(result.errors, dtype=str)}
    combos = list(zip(*(np.asarray(cols[k]).tolist() for k in swept), strict=True))
    parts: list[tuple[NDArray[np.intp], dict[str, Any]]] = []
    for combo in dict.fromkeys(combos):
        idx = np.flatnonzero([c == combo for c in combos])
        rows = {k: np.asarray(v)[idx] for k, v in member.items()}
        try:
            group = base.with_overrides(dict(zip(swept, combo, strict=True)))
            result = simulate_batch(pack(group, rows, idx.size), backend=backend, threads=threads)
        except MissingExtraError:
            raise  # the environment, not this combination: no row is "invalid" for it
        except ConfigError as exc:  # e.g. a sim.dt that does not divide sim.t_final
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
