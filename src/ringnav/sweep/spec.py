"""Sweep specifications: a base scenario, the fields to vary, and a root seed.

A spec is a TOML file::

    [sweep]
    base = "fig2"                  # bundled scenario or path to a .toml
    set = ["sim.t_final=20"]       # overrides of the base (optional)
    seed = 2024                    # root seed (default 0)
    chunk_size = 500               # runs per chunk (default 1000)

    [sweep.link]                   # copy a varied field into another (optional)
    "reference.x0" = "robot.x0"

    [grid]                         # full factorial; the first field varies slowest
    "robot.x0" = {start = -3, stop = 3, num = 41}
    "controller.sign" = {values = ["explicit", "implicit"]}

    [random]                       # n draws per grid point (optional)
    n = 100
    "robot.theta0" = {dist = "uniform", low = -3.14159, high = 3.14159}

Random distributions: ``uniform`` (low, high), ``normal`` (mean, std),
``loguniform`` (low, high > 0) and ``choice`` (values).

Seeds. Run ``i`` owns ``SeedSequence(seed, spawn_key=(i,))`` (the ``i``-th
child of ``SeedSequence(seed).spawn``): its first 32-bit word is the run's
``seed`` column and its ``disturbance.seed``; its own child ``(i, 0)`` draws the
run's random fields. A row therefore depends only on the root seed and its
index, never on chunking or on the machine, and replays with
``ringnav run BASE --set KEY=VALUE ...`` from the values in its row.
"""

from __future__ import annotations

import math
import shlex
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ringnav.core.errors import ConfigError
from ringnav.core.limits import check_runs
from ringnav.scenarios.batch_runs import FLEET_KEYS, SIM_KEYS, batch_entry, draws_random
from ringnav.scenarios.engines import BATCH, FLEET, RELEVANCE, batch_engine_for
from ringnav.scenarios.loader import Scenario, load_scenario
from ringnav.scenarios.pack import MEMBER_KEYS
from ringnav.scenarios.schema import key_for
from ringnav.sweep.bounds import check_fleet_sweep_budget, check_run_count, check_sweep_budget
from ringnav.sweep.fingerprint import fingerprint

#: Every key a sweep may vary. A lane schedule (``maneuver.lanes``) is varied as a whole
#: (``{values = [[[12, 2.6]], [[12, 2.6], [28, 2.0]]]}`` or ``dist = 'choice'``); its
#: column in the results holds each schedule as it is written after ``--set``.
SWEEPABLE: tuple[str, ...] = (*MEMBER_KEYS, *SIM_KEYS, *FLEET_KEYS)
#: Keys whose values are schedules (lists of ``[time, value]`` pairs), not numbers.
SCHEDULE_KEYS: tuple[str, ...] = ("maneuver.lanes",)


def schedule_literal(value: Sequence[Sequence[float]]) -> str:
    """A schedule as ``--set`` reads it back: ``[[12.0, 2.6], [28.0, 2.0]]``."""
    return "[" + ", ".join(f"[{float(a)!r}, {float(b)!r}]" for a, b in value) + "]"


def table_column(name: str, values: Sequence[Any] | NDArray[Any]) -> NDArray[Any]:
    """The values of a varied key as a column of the results table (schedules as text)."""
    if name in SCHEDULE_KEYS:
        return np.array([schedule_literal(v) for v in values], dtype=str)
    return np.asarray(values)


DISTRIBUTIONS = ("uniform", "normal", "loguniform", "choice")
_LEAF_KEYS = {"start", "stop", "num", "values", "dist"}


@dataclass(frozen=True, slots=True, kw_only=True)
class GridAxis:
    """One grid field and its values."""

    name: str
    values: tuple[Any, ...]


@dataclass(frozen=True, slots=True, kw_only=True)
class RandomField:
    """One randomly drawn field."""

    name: str
    dist: str
    args: tuple[Any, ...]

    def draw(self, rng: np.random.Generator) -> Any:
        """One value."""
        if self.dist == "uniform":
            return float(rng.uniform(*self.args))
        if self.dist == "normal":
            return float(rng.normal(*self.args))
        if self.dist == "loguniform":
            lo, hi = self.args
            return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))
        values = self.args
        return values[int(rng.integers(len(values)))]


@dataclass(frozen=True, kw_only=True)
class SweepSpec:
    """A parsed, validated sweep.

    Attributes
    ----------
    base : str
        Base scenario (bundled name or path).
    overrides : tuple of str
        ``KEY=VALUE`` applied to the base.
    seed : int
        Root seed.
    chunk_size : int
        Runs per chunk.
    grid : tuple of GridAxis
    random : tuple of RandomField
    n_random : int
        Draws per grid point (1 without a ``[random]`` table).
    links : mapping of target field to source field
    """

    base: str
    overrides: tuple[str, ...] = ()
    seed: int = 0
    chunk_size: int = 1000
    grid: tuple[GridAxis, ...] = ()
    random: tuple[RandomField, ...] = ()
    n_random: int = 1
    links: Mapping[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ConfigError("sweep.seed", f"must be an integer >= 0, got {self.seed!r}")
        if not isinstance(self.chunk_size, int) or self.chunk_size < 1:
            raise ConfigError(
                "sweep.chunk_size", f"must be an integer >= 1, got {self.chunk_size!r}"
            )
        if not isinstance(self.n_random, int) or self.n_random < 1:
            raise ConfigError("random.n", f"must be an integer >= 1, got {self.n_random!r}")
        names = [a.name for a in self.grid] + [r.name for r in self.random]
        if len(set(names)) != len(names):
            raise ConfigError("grid", "a field is varied twice (in [grid] and [random])")
        if not names and self.n_random == 1:
            raise ConfigError("grid", "the spec varies nothing; add a [grid] or [random] table")
        check_runs("grid" if self.size > self.n_random else "random.n", self.size)
        self._check_fields(names)

    def _check_fields(self, names: list[str]) -> None:
        """Each varied or linked key is sweepable, a random one shared by a batch is drawn
        by ``choice``, and each link's source is varied and its target not."""
        for name in [*names, *self.links]:
            key_for(name)
            if name not in SWEEPABLE:
                raise ConfigError(
                    name, f"cannot be swept; the sweepable keys are {', '.join(SWEEPABLE)}"
                )
        for r in self.random:
            if r.name in SIM_KEYS and r.dist != "choice":
                raise ConfigError(
                    r.name,
                    f"is shared by the runs of one batch: vary it in [grid] or with "
                    f"dist = 'choice', not {r.dist!r}",
                )
        for target, source in self.links.items():
            if source not in names:
                raise ConfigError(f"sweep.link.{target}", f"source {source!r} is not varied")
            if target in names:
                raise ConfigError(f"sweep.link.{target}", "is varied itself")

    @property
    def shape(self) -> tuple[int, ...]:
        """Grid shape (without the random draws)."""
        return tuple(len(a.values) for a in self.grid)

    @property
    def size(self) -> int:
        """Total number of runs (a Python int: no overflow)."""
        return math.prod(self.shape) * self.n_random

    @property
    def n_chunks(self) -> int:
        """Number of chunks."""
        return -(-self.size // self.chunk_size)

    @property
    def pure_grid(self) -> bool:
        """True without random fields (the results then also form an xarray grid)."""
        return not self.random and self.n_random == 1

    @property
    def varied(self) -> tuple[str, ...]:
        """Every varied field, grid first, then random, then linked copies."""
        return (
            *(a.name for a in self.grid),
            *(r.name for r in self.random),
            *self.links,
        )

    def scenario(self) -> Scenario:
        """The base scenario with the overrides applied."""
        return load_scenario(self.base, self.overrides)

    def values(self) -> dict[str, tuple[Any, ...] | None]:
        """The values each varied field takes (None: numbers drawn from a distribution)."""
        out: dict[str, tuple[Any, ...] | None] = {a.name: a.values for a in self.grid}
        for r in self.random:
            out[r.name] = r.args if r.dist == "choice" else None
        for target, source in self.links.items():
            out[target] = out[source]
        return out

    def seeds_matter(self, base: Scenario) -> bool:
        """True when some run draws a random disturbance (its ``disturbance.seed`` is used)."""
        return draws_random(base, self.values())

    def check(self, base: Scenario) -> None:
        """Refuse, before anything runs, a sweep the base's engine cannot run as asked.

        The base's entry in the engine table checks the batch
        (:func:`ringnav.scenarios.batch_runs.batch_entry`: the batch engine's
        :func:`~ringnav.scenarios.batch_runs.check_members`, the fleet's
        :func:`~ringnav.scenarios.batch_runs.check_fleet_members`). Also refused (the
        engine's :data:`SWEEP_BUDGETS`): a run of more RK4 steps than
        ``RINGNAV_MAX_STEPS``, and a chunk whose random disturbance tables exceed
        ``RINGNAV_MAX_MEMORY`` (:mod:`ringnav.core.limits`); for fleets, the largest
        episode and a chunk's episodes (:func:`ringnav.sweep.bounds.check_fleet_sweep_budget`).
        """
        columns = self.values()
        drawn = {r.name: (r.dist, r.args) for r in self.random}
        members = min(self.chunk_size, self.size)
        engine = batch_engine_for(base)
        batch_entry(engine).check(base, columns)
        SWEEP_BUDGETS[engine.name](base, columns, drawn, members)

    def fingerprint(self, base: Scenario | None = None) -> str:
        """A hash of everything that determines the results.

        It covers the spec, the text of the base file and of every file it
        inherits from (bundled ones included), the resolved base scenario after
        the overrides, and the package version
        (:func:`ringnav.sweep.fingerprint.fingerprint`). ``base`` is
        ``self.scenario()`` when the caller has it.
        """
        base = base if base is not None else self.scenario()
        return fingerprint(self.to_json(), self.base, base)

    def to_json(self) -> dict[str, Any]:
        """A JSON-able description (stored next to the results)."""
        return {
            "base": self.base,
            "overrides": list(self.overrides),
            "seed": self.seed,
            "chunk_size": self.chunk_size,
            "grid": {a.name: list(a.values) for a in self.grid},
            "random": {r.name: [r.dist, *r.args] for r in self.random},
            "n_random": self.n_random,
            "links": dict(self.links),
        }

    def run_seed(self, i: int) -> int:
        """The seed of run ``i`` (its ``disturbance.seed``)."""
        return int(np.random.SeedSequence(self.seed, spawn_key=(i,)).generate_state(1)[0])

    def rows(self, start: int, stop: int) -> tuple[dict[str, NDArray[Any]], NDArray[np.int64]]:
        """Varied values and seeds of runs ``start`` to ``stop - 1``."""
        idx = np.arange(start, stop, dtype=np.int64)
        cols: dict[str, NDArray[Any]] = {}
        if self.grid:
            coords = np.unravel_index(idx // self.n_random, self.shape)
            for axis, c in zip(self.grid, coords, strict=True):
                cols[axis.name] = _objects(axis.values)[c]
        seeds = np.array([self.run_seed(int(i)) for i in idx], dtype=np.int64)
        if self.random:
            draws: list[list[Any]] = [[] for _ in self.random]
            for i in idx:
                rng = np.random.default_rng(
                    np.random.SeedSequence(self.seed, spawn_key=(int(i), 0))
                )
                for j, r in enumerate(self.random):
                    draws[j].append(r.draw(rng))
            for r, vals in zip(self.random, draws, strict=True):
                cols[r.name] = _objects(vals)
        for target, source in self.links.items():
            cols[target] = cols[source]
        return {k: _tidy(k, v) for k, v in cols.items()}, seeds


def _batch_budget(
    base: Scenario,
    columns: Mapping[str, tuple[Any, ...] | None],
    drawn: Mapping[str, tuple[str, tuple[Any, ...]]],
    members: int,
) -> None:
    check_sweep_budget(base, columns, drawn, members, random=draws_random(base, columns))


#: Each batch engine's size check of a sweep, keyed by its entry in the engine table.
SWEEP_BUDGETS = {BATCH.name: _batch_budget, FLEET.name: check_fleet_sweep_budget}


def _objects(values: Sequence[Any]) -> NDArray[Any]:
    """The values as a 1-D object array, one element each (``np.asarray`` would make
    schedules of one length a 3-D array of numbers)."""
    out = np.empty(len(values), dtype=object)
    for i, v in enumerate(values):
        out[i] = v
    return out


def _tidy(name: str, col: NDArray[Any]) -> NDArray[Any]:
    """Numeric object columns become float64, schedules stay tuples, others text."""
    if name in SCHEDULE_KEYS:
        return col
    if all(isinstance(v, int | float) and not isinstance(v, bool) for v in col.tolist()):
        return col.astype(np.float64)
    return col.astype(str)


def _leaves(table: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in table.items():
        name = f"{prefix}{k}"
        if isinstance(v, Mapping) and not (_LEAF_KEYS & set(v)):
            out.update(_leaves(v, f"{name}."))
        else:
            out[name] = v
    return out


def _grid_axis(name: str, v: Any) -> GridAxis:
    where = f"grid.{name}"
    if not isinstance(v, Mapping):
        raise ConfigError(where, "must be {start, stop, num} or {values = [...]}")
    if "values" in v:
        values = v["values"]
        if not isinstance(values, list) or not values:
            raise ConfigError(where, "values must be a non-empty list")
        key = key_for(name)
        return GridAxis(name=name, values=tuple(key.parse(name, x) for x in values))
    if name in SCHEDULE_KEYS:
        raise ConfigError(where, "a schedule is varied with {values = [...]} only")
    missing = {"start", "stop", "num"} - set(v)
    if missing:
        raise ConfigError(
            where, f"needs start, stop and num (missing {', '.join(sorted(missing))})"
        )
    num = v["num"]
    if isinstance(num, bool) or not isinstance(num, int) or num < 1:
        raise ConfigError(f"{where}.num", f"must be an integer >= 1, got {num!r}")
    check_runs(f"{where}.num", num)  # before the axis is made: one axis alone may not exceed it
    start = key_for(name).parse(f"{where}.start", v["start"])
    stop = key_for(name).parse(f"{where}.stop", v["stop"])
    if not isinstance(start, float) or not isinstance(stop, float):
        raise ConfigError(where, "start and stop must be numbers")
    return GridAxis(name=name, values=tuple(float(x) for x in np.linspace(start, stop, num)))


def _random_field(name: str, v: Any) -> RandomField:
    where = f"random.{name}"
    if not isinstance(v, Mapping) or "dist" not in v:
        raise ConfigError(
            where, f"must be {{dist = ..., ...}} with dist in {', '.join(DISTRIBUTIONS)}"
        )
    dist = v["dist"]
    need = {
        "uniform": ("low", "high"),
        "normal": ("mean", "std"),
        "loguniform": ("low", "high"),
        "choice": ("values",),
    }
    if dist not in need:
        raise ConfigError(
            f"{where}.dist", f"must be one of {', '.join(DISTRIBUTIONS)}, got {dist!r}"
        )
    missing = [k for k in need[dist] if k not in v]
    if missing:
        raise ConfigError(where, f"dist = {dist!r} needs {', '.join(need[dist])}")
    if name in SCHEDULE_KEYS and dist != "choice":
        raise ConfigError(
            f"{where}.dist", f"a schedule is drawn with dist = 'choice' only, got {dist!r}"
        )
    if dist == "choice":
        values = v["values"]
        if not isinstance(values, list) or not values:
            raise ConfigError(f"{where}.values", "must be a non-empty list")
        return RandomField(
            name=name, dist=dist, args=tuple(key_for(name).parse(name, x) for x in values)
        )
    a, b = (float(key_for(name).parse(f"{where}.{k}", v[k])) for k in need[dist])
    if dist in ("uniform", "loguniform") and not a < b:
        raise ConfigError(where, f"needs low < high, got {a} and {b}")
    if dist == "loguniform" and a <= 0:
        raise ConfigError(f"{where}.low", f"must be > 0 for loguniform, got {a}")
    if dist == "normal" and b < 0:
        raise ConfigError(f"{where}.std", f"must be >= 0, got {b}")
    return RandomField(name=name, dist=dist, args=(a, b))


def parse_spec(doc: Mapping[str, Any], *, source: str = "spec") -> SweepSpec:
    """A :class:`SweepSpec` from a parsed TOML document."""
    unknown = set(doc) - {"sweep", "grid", "random"}
    if unknown:
        raise ConfigError(
            source, f"unknown table(s) {', '.join(sorted(unknown))}; allowed: sweep, grid, random"
        )
    sw = dict(doc.get("sweep", {}))
    if "base" not in sw:
        raise ConfigError("sweep.base", "is required (a bundled scenario name or a .toml path)")
    allowed = {"base", "set", "seed", "chunk_size", "link"}
    extra = set(sw) - allowed
    if extra:
        raise ConfigError(
            f"sweep.{sorted(extra)[0]}", f"unknown key; [sweep] allows {', '.join(sorted(allowed))}"
        )
    overrides = sw.get("set", [])
    if not isinstance(overrides, list) or not all(isinstance(s, str) for s in overrides):
        raise ConfigError("sweep.set", "must be a list of 'KEY=VALUE' strings")
    links = _leaves(sw.get("link", {}))
    for t, s in links.items():
        if not isinstance(s, str):
            raise ConfigError(f"sweep.link.{t}", f"must name a varied field, got {s!r}")
    grid_doc = _leaves(doc.get("grid", {}))
    rand_doc = dict(doc.get("random", {}))
    n_random = rand_doc.pop("n", 1 if not rand_doc else None)
    if n_random is None:
        raise ConfigError("random.n", "is required with random fields (draws per grid point)")
    check_run_count(grid_doc, n_random)  # before any axis is built
    grid = tuple(_grid_axis(k, v) for k, v in grid_doc.items())
    rand = tuple(_random_field(k, v) for k, v in _leaves(rand_doc).items())
    spec = SweepSpec(
        base=str(sw["base"]),
        overrides=tuple(overrides),
        seed=sw.get("seed", 0),
        chunk_size=sw.get("chunk_size", 1000),
        grid=grid,
        random=rand,
        n_random=n_random,
        links=links,
    )
    spec.scenario()  # validate the base and its overrides now
    return spec


def load_spec(path: str | Path) -> SweepSpec:
    """Read and validate a sweep spec file."""
    p = Path(path)
    if not p.is_file():
        raise ConfigError("spec", f"no such file {str(path)!r}")
    try:
        doc = tomllib.loads(p.read_text("utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError("spec", f"{path} is not valid TOML: {exc}") from None
    except UnicodeDecodeError as exc:
        raise ConfigError("spec", f"{path} is not UTF-8 text (byte {exc.start})") from None
    except OSError as exc:
        raise ConfigError("spec", f"{path} cannot be read: {exc.strerror or exc}") from None
    base_dir = p.parent
    sw = doc.get("sweep", {})
    base = sw.get("base") if isinstance(sw, Mapping) else None
    if isinstance(base, str) and base.endswith(".toml") and not Path(base).is_absolute():
        sw["base"] = str(base_dir / base)
    return parse_spec(doc, source=str(path))


def replay_command(spec: SweepSpec, row: Mapping[str, Any], seed: int, out: str = "replay") -> str:
    """The ``ringnav run`` command that replays one row, quoted for a POSIX shell."""
    base = spec.scenario()

    def value(name: str) -> Any:
        return row[name] if name in spec.varied else base.get(name)

    def moot(name: str) -> bool:
        # A value that does nothing for this row (a circle's phase for a VdP row):
        # the batch ignores it for the row, and `ringnav run` would refuse it.
        rule = RELEVANCE.get(name)
        return rule is not None and not rule.when(value(rule.depends_on))

    parts = ["ringnav", "run", spec.base]
    sets = [s for s in spec.overrides if not moot(s.partition("=")[0].strip())]
    sets += [
        f"{name}={_literal(_typed(name, row[name]))}" for name in spec.varied if not moot(name)
    ]
    if "disturbance.seed" not in spec.varied and value("disturbance.kind") == "random":
        sets.append(f"disturbance.seed={seed}")
    seed_key = batch_entry(batch_engine_for(base)).seed_key  # a fleet's: its start seed
    if seed_key is not None and seed_key not in spec.varied:
        sets.append(f"{seed_key}={seed}")
    parts += [f"--set {shlex.quote(s)}" for s in sets]  # a lane schedule has spaces
    parts += ["--out", shlex.quote(out)]
    return " ".join(parts)


def _typed(name: str, v: Any) -> Any:
    """An integer key's value as an int (a results column holds numbers as floats)."""
    if key_for(name).kind == "int" and isinstance(v, float | np.floating) and float(v).is_integer():
        return int(v)
    return v


def _literal(v: Any) -> str:
    if isinstance(v, tuple | list):  # a schedule
        return schedule_literal(v)
    if isinstance(v, float | np.floating):
        return repr(float(v))
    if isinstance(v, int | np.integer):
        return str(int(v))
    return str(v)


def as_overrides(names: Sequence[str], values: Sequence[Any]) -> list[str]:
    """``KEY=VALUE`` strings for ``load_scenario``."""
    return [f"{n}={_literal(v)}" for n, v in zip(names, values, strict=True)]


#: The package holding the example specs of ``ringnav sweep --example NAME``.
_EXAMPLES = "ringnav.sweep.data"


def example_names() -> list[str]:
    """Names of the example sweep specs shipped with ringnav, sorted."""
    files = resources.files(_EXAMPLES).iterdir()
    return sorted(p.name[:-5] for p in files if p.name.endswith(".toml"))


def example_text(name: str) -> str:
    """The text of the example spec ``name``; refuses an unknown name with the known ones."""
    names = example_names()
    if name not in names:
        raise ConfigError("--example", f"unknown example {name!r}; one of {', '.join(names)}")
    return resources.files(_EXAMPLES).joinpath(f"{name}.toml").read_text("utf-8")


def load_example(name: str) -> SweepSpec:
    """The example spec ``name``, read and validated like :func:`load_spec`."""
    return parse_spec(tomllib.loads(example_text(name)), source=f"example {name}")


def example_listing() -> str:
    """One line per example (its name and the first line of its comment), then their folder."""
    names = example_names()
    width = max(len(n) for n in names)
    lines = []
    for name in names:
        first = example_text(name).splitlines()[0].removeprefix("#").strip()
        lines.append(f"{name:<{width}}  {first}")
    lines.append(f"(the files are in {resources.files(_EXAMPLES)}; copy one to edit it)")
    return "\n".join(lines) + "\n"
