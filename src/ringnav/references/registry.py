"""Reference kinds by name: what ``reference.kind`` may be, and how each is built.

One entry per kind: a builder from the scenario's ``reference.*`` values to a
:class:`~ringnav.references.base.Reference`, and the code of the kind in the
batch kernels (``None``: the batch engine does not simulate it and refuses it
with a clear error). :func:`ringnav.scenarios.build.build_reference` and
:func:`ringnav.batch.pack` look kinds up here; an unknown name is a
:class:`~ringnav.errors.ConfigError` naming the known ones. See
``docs/EXTENDING.md`` for adding a kind.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

from ringnav.errors import ConfigError
from ringnav.references.base import Reference
from ringnav.references.circle import Circle
from ringnav.references.ring import Ring
from ringnav.references.vdp import VanDerPol

#: Codes of the kinds the batch kernels simulate (``batch.layout.REF_KIND``).
BATCH_VDP, BATCH_CIRCLE = 0, 1


class Values(Protocol):
    """Scenario values by ``section.key`` (a :class:`~ringnav.scenarios.Scenario` or a dict)."""

    def __getitem__(self, key: str, /) -> Any: ...


@dataclass(frozen=True, slots=True, kw_only=True)
class ReferenceKind:
    """How to build one kind of reference.

    Parameters
    ----------
    build : callable
        ``build(values) -> Reference``; ``values[key]`` is the scenario value of
        ``reference.<key>`` (and any other ``section.key``).
    batch_code : int or None
        The kind's code in the batch kernels, or None if they do not simulate it.
    """

    build: Callable[[Values], Reference]
    batch_code: int | None = None


def _ring(values: Values) -> dict[str, Any]:
    ring = Ring(
        rho=values["reference.rho"],
        cx=values["reference.cx"],
        cy=values["reference.cy"],
        direction=values["reference.direction"],
    )
    return {"ring": ring}


REFERENCE_KINDS: dict[str, ReferenceKind] = {
    "vdp": ReferenceKind(
        build=lambda v: VanDerPol(mu=v["reference.mu"], eps=v["reference.eps"], **_ring(v)),
        batch_code=BATCH_VDP,
    ),
    "circle": ReferenceKind(
        build=lambda v: Circle(rate=v["reference.mu"], **_ring(v)), batch_code=BATCH_CIRCLE
    ),
}


def register_reference(name: str, kind: ReferenceKind) -> None:
    """Add (or replace) the reference kind ``name``."""
    REFERENCE_KINDS[name] = kind


def reference_kind(name: str) -> ReferenceKind:
    """The entry of ``name``; a :class:`ConfigError` naming the known kinds if there is none."""
    try:
        return REFERENCE_KINDS[name]
    except KeyError:
        known = ", ".join(repr(k) for k in REFERENCE_KINDS)
        raise ConfigError(
            "reference.kind", f"unknown kind {name!r}; registered kinds: {known}"
        ) from None


def batch_codes() -> dict[str, int]:
    """``{name: code}`` of the kinds the batch kernels simulate."""
    return {k: e.batch_code for k, e in REFERENCE_KINDS.items() if e.batch_code is not None}
