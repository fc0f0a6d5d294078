"""Write a scenario back as a TOML file that ``ringnav run`` loads to the same values.

:func:`scenario_toml` is what the explorer's export button downloads: a
self-contained file (no ``scenario.base``) holding every key the scenario sets
or inherits with a value other than the default. Numbers are written with
``repr``, which reads back to the same float, so the run of the file is the
run of the scenario to the last bit.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

from ringnav.core.errors import ConfigError
from ringnav.scenarios.engines import engine_for, refusal
from ringnav.scenarios.keys import REQUIRED
from ringnav.scenarios.loader import Scenario
from ringnav.scenarios.schema import SCHEMA, key_for

#: Keys that describe where a scenario came from, not what it runs.
_NOT_WRITTEN = frozenset({"scenario.base"})


def toml_value(field: str, value: Any) -> str:
    """One TOML literal for ``value`` (numbers exact, strings quoted, lists nested)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ConfigError(field, f"must be finite to be written to TOML, got {value!r}")
        return repr(value)
    if isinstance(value, str):
        escaped = value.replace("\\", "\\\\").replace('"', '\\"')
        return f'"{escaped}"'
    if isinstance(value, list | tuple):
        return "[" + ", ".join(toml_value(field, v) for v in value) + "]"
    raise ConfigError(field, f"cannot be written to TOML: {value!r}")


def _written_keys(sc: Scenario, include: frozenset[str]) -> list[str]:
    keys = []
    for section, entries in SCHEMA.items():
        for name, key in entries.items():
            field = f"{section}.{name}"
            if field in _NOT_WRITTEN or field not in sc.values:
                continue
            value = sc.values[field]
            if value is None:
                continue
            if (
                field in sc.explicit
                or field in include
                or key.default is REQUIRED
                or value != key.default
            ):
                keys.append(field)
    return keys


def _moot_in_file(sc: Scenario, fields: Iterable[str]) -> set[str]:
    """Keys that ``sc`` accepts but a file setting all of ``fields`` would have refused.

    A file's value that an override made moot (a sinusoid's amplitude after
    ``disturbance.kind = "none"``) is accepted as inherited, but would be refused
    once written out as explicit: it is left out, as it changes nothing.
    """
    fields = list(fields)
    written = Scenario(
        name=sc.name,
        values=sc.values,
        source=sc.source,
        explicit=frozenset(fields),
    )
    engine = engine_for(sc)
    return {
        f
        for f in fields
        if refusal(written, engine, f) is not None and refusal(sc, engine, f) is None
    }


def scenario_toml(sc: Scenario, *, header: str = "", include: Iterable[str] = ()) -> str:
    """The TOML text of ``sc``: its explicit and non-default values, section by section.

    ``include`` names keys written even at their default (the explorer's controls),
    unless a file could not set them (a key that does nothing in ``sc``).
    """
    fields = _written_keys(sc, frozenset(include))
    moot = _moot_in_file(sc, fields)
    lines = [f"# {line}" if line else "#" for line in header.splitlines()]
    section = ""
    for field in fields:
        if field in moot:
            continue
        key_for(field)
        sec, _, name = field.partition(".")
        if sec != section:
            if lines:
                lines.append("")
            lines.append(f"[{sec}]")
            section = sec
        lines.append(f"{name} = {toml_value(field, sc.values[field])}")
    return "\n".join(lines) + "\n"
