"""Strict JSON: the one encoder of every JSON file and string ringnav writes.

RFC 8259 has no ``NaN`` or ``Infinity``; Python's :mod:`json` writes them by
default and strict parsers (``jq``, JavaScript's ``JSON.parse``, Go, Rust's
serde_json) reject the file. :func:`strict` turns every non-finite float into
``None`` (``null``), numpy scalars and arrays into Python numbers and lists,
tuples into lists; :func:`dumps` then encodes with ``allow_nan=False``, so a
non-finite value that slipped through is an error here, not a broken file.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np


def strict(value: Any, default: Callable[[Any], Any] | None = None) -> Any:
    """``value`` with non-finite floats as None, numpy values and tuples as plain JSON types.

    ``default`` converts any other object (e.g. ``str``); without it such an
    object raises :class:`TypeError`.
    """
    if value is None or isinstance(value, bool | str | int):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, Mapping):
        return {str(k): strict(v, default) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [strict(v, default) for v in value]
    if isinstance(value, np.ndarray):
        return strict(value.tolist(), default)
    if isinstance(value, np.generic):
        return strict(value.item(), default)
    if default is None:
        raise TypeError(f"cannot write {type(value).__name__} {value!r} as JSON")
    return strict(default(value))


def dumps(
    value: Any, *, indent: int | None = 2, default: Callable[[Any], Any] | None = None
) -> str:
    """Strict JSON text of ``value`` (with a final newline when indented)."""
    text = json.dumps(strict(value, default), indent=indent, allow_nan=False)
    return text + "\n" if indent is not None else text


def canonical(value: Any, default: Callable[[Any], Any] | None = None) -> str:
    """The canonical JSON text of ``value``: sorted keys, no spaces, ASCII, strict.

    Equal values give equal text (a float is written as its shortest
    round-trip ``repr``), so it can be hashed. ``default`` as in :func:`strict`.
    """
    return json.dumps(
        strict(value, default),
        sort_keys=True,
        separators=(",", ":"),
        ensure_ascii=True,
        allow_nan=False,
    )


def loads(text: str) -> Any:
    """Parse strict JSON: ``NaN``, ``Infinity`` and ``-Infinity`` are refused."""

    def refuse(name: str) -> Any:
        raise ValueError(f"not strict JSON: {name}")

    return json.loads(text, parse_constant=refuse)
