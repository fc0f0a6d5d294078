"""The scenario schema: every key a scenario file or ``--set`` may use.

A scenario is a TOML file with sections ``[scenario]``, ``[reference]``,
``[robot]``, ``[controller]``, ``[disturbance]``, ``[sim]`` and ``[paper]``,
and for the robot replica ``[plant]``, ``[sensors]``, ``[estimator]``,
``[runtime]`` and ``[faults]``.
This module lists every allowed key with its type, default and meaning; any
other key is an error. The keys are not written here: each is a field of a
section dataclass in :mod:`ringnav.scenarios.config`, which carries its
:class:`~ringnav.scenarios.keys.Key` (kind, choices, default, unit and meaning).
Numbers may be written as TOML numbers or as simple expressions in ``pi``
(``"pi/4"``, ``"-3*pi/2"``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ringnav.core.errors import ConfigError
from ringnav.scenarios.config import SECTIONS, PaperSection, section_keys
from ringnav.scenarios.keys import REQUIRED, Key, to_number, to_schedule

__all__ = [
    "PAPER_KEYS",
    "REQUIRED",
    "SCHEMA",
    "Key",
    "flatten",
    "key_for",
    "to_number",
    "to_schedule",
]

#: The metrics a ``[paper]`` section may quote (see :mod:`ringnav.metrics`).
PAPER_KEYS: tuple[str, ...] = tuple(section_keys(PaperSection))

#: Every scenario key, section by section, read off the fields of the section
#: dataclasses (:data:`ringnav.scenarios.config.SECTIONS`).
SCHEMA: dict[str, dict[str, Key]] = {
    section: section_keys(cls) for section, cls in SECTIONS.items()
}


def key_for(field: str) -> Key:
    """The schema entry of ``section.key``; unknown fields raise :class:`ConfigError`."""
    section, _, name = field.partition(".")
    if section not in SCHEMA:
        allowed = ", ".join(SCHEMA)
        raise ConfigError(field, f"unknown section {section!r}; sections are {allowed}")
    keys = SCHEMA[section]
    if name not in keys:
        allowed = ", ".join(keys)
        raise ConfigError(field, f"unknown key; [{section}] allows {allowed}")
    return keys[name]


def flatten(doc: Mapping[str, Any]) -> dict[str, Any]:
    """``{"robot": {"x0": 1}}`` -> ``{"robot.x0": 1}``, rejecting unknown keys."""
    flat: dict[str, Any] = {}
    for section, body in doc.items():
        if not isinstance(body, Mapping):
            raise ConfigError(section, "must be a [section] table of key = value lines")
        for name, value in body.items():
            field = f"{section}.{name}"
            key_for(field)
            flat[field] = value
    return flat
