"""The fields of a scenario section: each carries its scenario key.

:func:`setting` declares a field of a section dataclass
(:mod:`ringnav.scenarios.sections`, :mod:`ringnav.scenarios.replica_sections`)
together with its :class:`~ringnav.scenarios.keys.Key`; :func:`section_keys`
reads the keys back, and :func:`prefixed` turns a bare field name in an error
into ``section.field``.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import field, fields
from typing import Any, ClassVar, Protocol, TypeVar

from ringnav.core.errors import ConfigError, prefixed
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


class _Section(Protocol):
    SECTION: ClassVar[str]


SectionT = TypeVar("SectionT", bound=_Section)


@contextmanager
def checking(section: SectionT, rename: Mapping[str, str] | None = None) -> Iterator[SectionT]:
    """Build a model from ``section``: ``with checking(sc.config.sim) as cfg: SimConfig(...)``.

    A :class:`ConfigError` the model raises for a bare field is re-raised as the
    section's key (:func:`~ringnav.core.errors.prefixed` with the section's
    ``SECTION`` and ``rename``).
    """
    with prefixed(section.SECTION, rename):
        yield section


def values_of(source: object, names: Sequence[str], *, prefix: str = "") -> dict[str, Any]:
    """The keyword arguments that copy the attributes ``names`` of ``source`` to a model.

    ``{name: source.<prefix><name>}``, in the order of ``names``: a model built
    from the fields of a section, ``SimConfig(**values_of(cfg, ("dt", "rtol")))``.
    A ``prefix`` is where the source's names carry one that the model's do not
    (``values_of(cfg, ("rate",), prefix="gyro_")`` gives ``{"rate": cfg.gyro_rate}``).
    """
    return {name: getattr(source, f"{prefix}{name}") for name in names}


def not_negative(name: str, value: float, why: str = "") -> None:
    if value < 0:
        raise ConfigError(name, f"must be >= 0{why}, got {value!r}")
