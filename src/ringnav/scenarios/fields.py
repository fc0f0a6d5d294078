"""The fields of a scenario section: each carries its scenario key.

:func:`setting` declares a field of a section dataclass
(:mod:`ringnav.scenarios.sections`, :mod:`ringnav.scenarios.replica_sections`)
together with its :class:`~ringnav.scenarios.keys.Key`; :func:`section_keys`
reads the keys back, and :func:`prefixed` turns a bare field name in an error
into ``section.field``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import field, fields
from typing import Any

from ringnav.core.errors import ConfigError
from ringnav.scenarios.keys import REQUIRED, Key

#: The message for a required key that is not set.
NOT_SET = "is required but not set (in the file or with --set)"

Pair = tuple[float, float]


def setting(
    kind: str,
    default: Any = REQUIRED,
    doc: str = "",
    choices: Sequence[str] = (),
    *,
    unset: bool = False,
) -> Any:
    """A section field and its scenario key.

    Parameters
    ----------
    kind : str
        The TOML kind (:class:`~ringnav.scenarios.keys.Key`): ``number``, ``int``,
        ``bool``, ``choice``, ``phase``, ``optional``, ``schedule`` or ``str``.
    default : optional
        The value when the file does not give one; ``REQUIRED`` for none.
    doc : str
        Meaning and unit, as ``ringnav scenarios --keys`` prints them.
    choices : sequence of str
        The allowed values of a ``choice``: a tuple, or a live view such as
        :data:`ringnav.references.registry.REFERENCE_NAMES` (kept as it is).
    unset : bool
        For a key without a default that only some uses need (the VdP start, the
        paper's numbers): the field is ``None`` when the file does not give it,
        instead of leaving the whole section unset.
    """
    meta = {
        "key": Key(kind, default, doc, tuple(choices) if isinstance(choices, list) else choices)
    }
    if default is not REQUIRED:
        return field(default=default, metadata=meta)
    if unset:
        return field(default=None, metadata=meta)
    return field(metadata=meta)


def section_keys(cls: type) -> dict[str, Key]:
    """The scenario keys of a section dataclass, in field order."""
    return {f.name: f.metadata["key"] for f in fields(cls)}


def not_negative(name: str, value: float, why: str = "") -> None:
    if value < 0:
        raise ConfigError(name, f"must be >= 0{why}, got {value!r}")
