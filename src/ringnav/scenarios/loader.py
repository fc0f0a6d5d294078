"""Load scenario files (bundled or the user's), apply ``--set`` overrides, validate."""

from __future__ import annotations

import tomllib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from ringnav.core.errors import ConfigError
from ringnav.scenarios.config import NOT_SET, ScenarioConfig, parse_values
from ringnav.scenarios.schema import flatten, key_for

_DATA = "ringnav.scenarios.data"
_BASE_IN_FILE = (
    "is read when the file is loaded and cannot be overridden; "
    "write a scenario file with `base = ...` instead"
)


@dataclass(frozen=True, slots=True)
class Scenario:
    """A validated scenario: every schema key resolved to a value (or left unset).

    ``values`` maps ``section.key`` to its parsed value (the flat view that sweeps,
    the engine checks and ``scenario.json`` use); required keys that the file
    does not give are absent and reported by whatever needs them. ``config`` is
    the typed view of the same values (``sc.config.reference.mu``), built and
    validated with the scenario (:class:`~ringnav.scenarios.config.ScenarioConfig`).
    ``explicit`` holds the keys set by the scenario's own file, ``--set`` or
    :meth:`with_overrides` (not inherited through ``scenario.base``), and
    ``overridden`` those set by ``--set`` or :meth:`with_overrides`: a key set
    there that does nothing in the scenario is refused
    (:mod:`ringnav.scenarios.engines`).
    """

    name: str
    values: Mapping[str, Any] = field(default_factory=dict)
    source: str = ""
    explicit: frozenset[str] = frozenset()
    overridden: frozenset[str] = frozenset()
    config: ScenarioConfig = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "config", ScenarioConfig.from_values(self.values))

    def __getitem__(self, field_name: str) -> Any:
        if field_name not in self.values:
            key_for(field_name)
            raise ConfigError(field_name, NOT_SET)
        return self.values[field_name]

    def get(self, field_name: str, default: Any = None) -> Any:
        """The value of ``section.key``, or ``default`` when unset."""
        return self.values.get(field_name, default)

    @property
    def paper(self) -> dict[str, float]:
        """The paper's reported numbers quoted in the ``[paper]`` section."""
        return {
            k.split(".", 1)[1]: v
            for k, v in self.values.items()
            if k.startswith("paper.") and v is not None
        }

    def with_overrides(self, overrides: Mapping[str, Any]) -> Scenario:
        """A copy with some ``section.key`` values replaced (and validated)."""
        if "scenario.base" in overrides:
            raise ConfigError("scenario.base", _BASE_IN_FILE)
        raw = {**self.values, **overrides}
        return Scenario(
            name=self.name,
            values=_resolve(raw),
            source=self.source,
            explicit=self.explicit | frozenset(overrides),
            overridden=self.overridden | frozenset(overrides),
        )


def bundled_names() -> list[str]:
    """Names of the bundled scenarios, sorted."""
    files = resources.files(_DATA).iterdir()
    return sorted(p.name[:-5] for p in files if p.name.endswith(".toml"))


def _read(
    name_or_path: str, seen: tuple[str, ...] = (), relative_to: Path | None = None
) -> tuple[dict[str, Any], str, str, frozenset[str]]:
    """Raw flat values of a scenario, following ``scenario.base``.

    Returns (values, name, source, keys the file itself sets). A relative
    ``scenario.base`` path is taken relative to the file that names it.
    """
    path = Path(name_or_path)
    if relative_to is not None and not path.is_absolute():
        path = relative_to / path
    if name_or_path in bundled_names():
        text = resources.files(_DATA).joinpath(f"{name_or_path}.toml").read_text("utf-8")
        name, source = name_or_path, f"bundled:{name_or_path}"
    elif path.suffix == ".toml" or path.exists():
        if not path.is_file():
            raise ConfigError(
                "scenario",
                f"no such file {name_or_path!r}; bundled scenarios are "
                f"{', '.join(bundled_names())}",
            )
        try:
            text = path.read_text("utf-8")
        except UnicodeDecodeError as exc:
            raise ConfigError(
                "scenario", f"{path} is not UTF-8 text (byte {exc.start}); save it as UTF-8"
            ) from None
        except OSError as exc:
            raise ConfigError("scenario", f"cannot read {path}: {exc.strerror or exc}") from None
        name, source = path.stem, name_or_path if relative_to is None else str(path)
    else:
        raise ConfigError(
            "scenario",
            f"unknown scenario {name_or_path!r}; bundled scenarios are "
            f"{', '.join(bundled_names())} (or give a path to a .toml file)",
        )
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError("scenario", f"{source} is not valid TOML: {exc}") from None
    flat = flatten(doc)
    own = frozenset(flat)
    base = flat.get("scenario.base", "")
    if base:
        if base in seen:
            raise ConfigError("scenario.base", f"circular base chain through {base!r}")
        here = None if source.startswith("bundled:") else path.parent
        parent, _, _, _ = _read(str(base), (*seen, name_or_path), here)
        # What describes the parent (its name, figure, the paper's numbers for it)
        # is not inherited; only the model and simulation values are.
        parent = {
            k: v
            for k, v in parent.items()
            if not k.startswith("paper.")
            and not (k.startswith("scenario.") and k != "scenario.kind")
        }
        flat = {**parent, **flat}
    flat.setdefault("scenario.name", name)
    return flat, name, source, own


def _resolve(raw: Mapping[str, Any]) -> dict[str, Any]:
    values = parse_values(raw)
    for fname in raw:
        key_for(fname)
    return values


def parse_assignment(text: str) -> tuple[str, Any]:
    """Parse one ``--set KEY=VALUE``; VALUE is a TOML literal or a bare string."""
    field_name, sep, raw = text.partition("=")
    field_name = field_name.strip()
    if not sep or not field_name:
        raise ConfigError("--set", f"expected KEY=VALUE, got {text!r}")
    key_for(field_name)
    if field_name == "scenario.base":
        raise ConfigError(field_name, _BASE_IN_FILE)
    raw = raw.strip()
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    return field_name, value


def load_scenario(name_or_path: str, assignments: Iterable[str] = ()) -> Scenario:
    """Load a bundled scenario by name (or a TOML file by path) and apply ``--set`` strings.

    Raises
    ------
    ConfigError
        For a missing scenario, an unknown key, or a value of the wrong type.
    """
    raw, name, source, own = _read(name_or_path)
    overridden = set()
    for text in assignments:
        k, v = parse_assignment(text)
        raw[k] = v
        overridden.add(k)
    return Scenario(
        name=str(raw.get("scenario.name") or name),
        values=_resolve(raw),
        source=source,
        explicit=own | overridden,
        overridden=frozenset(overridden),
    )
