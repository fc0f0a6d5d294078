"""One scenario key: its TOML kind, default and doc, and the parsers of TOML values.

A :class:`Key` is what a field of a scenario config (:mod:`ringnav.scenarios.config`)
carries in its metadata; :mod:`ringnav.scenarios.schema` collects them. Numbers may
be written as TOML numbers or as simple expressions in ``pi`` (``"pi/4"``,
``"-3*pi/2"``).
"""

from __future__ import annotations

import ast
import math
import operator
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from ringnav.core.errors import ConfigError

#: The default of a key that has none: a scenario must give it where it is used.
REQUIRED: Any = object()


@dataclass(frozen=True, slots=True)
class Key:
    """One scenario key: its type, default and description."""

    kind: str  # "number" | "int" | "str" | "choice" | "phase" | "bool" | LIST_KINDS
    default: Any = REQUIRED
    doc: str = ""
    choices: Sequence[str] = ()

    def parse(self, field: str, value: Any) -> Any:
        """Check and convert ``value``; raise :class:`ConfigError` naming ``field``.

        The parser is the kind's in :data:`PARSERS` (a string for any other kind)."""
        if self.kind == "choice":
            return to_choice(field, value, self.choices)
        return PARSERS.get(self.kind, to_str)(field, value)


def to_int(field: str, value: Any) -> int:
    """An integer (not a bool)."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise ConfigError(field, f"must be an integer, got {value!r}")
    return value


def to_bool(field: str, value: Any) -> bool:
    """``true`` or ``false``."""
    if not isinstance(value, bool):
        raise ConfigError(field, f"must be true or false, got {value!r}")
    return value


def to_str(field: str, value: Any) -> str:
    """A string."""
    if not isinstance(value, str):
        raise ConfigError(field, f"must be a string, got {value!r}")
    return value


def to_choice(field: str, value: Any, choices: Sequence[str]) -> str:
    """One of ``choices``."""
    if value not in choices:
        allowed = ", ".join(repr(c) for c in choices)
        raise ConfigError(field, f"must be one of {allowed}, got {value!r}")
    return value


def to_phase(field: str, value: Any) -> float | str:
    """A phase: a number (rad) or ``"nearest"``."""
    if value == "nearest":
        return value
    try:
        return to_number(field, value)
    except ConfigError:
        raise ConfigError(field, f"must be a number (rad) or 'nearest', got {value!r}") from None


def to_optional(field: str, value: Any) -> float | None:
    """A number, or none (``"none"``)."""
    return None if value in (None, "none") else to_number(field, value)


def to_schedule(field: str, value: Any) -> tuple[tuple[float, float], ...]:
    """A list of ``[time, value]`` pairs, e.g. ``[[10, 2.5], [30, 2.0]]``."""
    return tuple((t, v) for t, v in _rows(field, value, 2, "[time, value] pairs", show="list"))


def to_numbers(field: str, value: Any) -> tuple[float, ...]:
    """A list of numbers (or ``pi`` expressions), e.g. ``[1.0, "pi/2"]``."""
    if not isinstance(value, list | tuple):
        raise ConfigError(field, f"must be a list of numbers, got {value!r}")
    return tuple(to_number(field, v) for v in value)


def to_ints(field: str, value: Any) -> tuple[int, ...]:
    """A list of integers, e.g. ``[3, 4, 5]``."""
    if not isinstance(value, list | tuple) or any(
        isinstance(v, bool) or not isinstance(v, int) for v in value
    ):
        raise ConfigError(field, f"must be a list of integers, got {value!r}")
    return tuple(value)


def to_poses(field: str, value: Any) -> tuple[tuple[float, float, float], ...]:
    """A list of ``[x, y, theta]`` poses, e.g. ``[[3, 0, "pi/2"], [-3, 0, 0]]``."""
    return tuple((x, y, th) for x, y, th in _rows(field, value, 3, "[x, y, theta] poses"))


def _rows(
    field: str, value: Any, size: int, what: str, *, show: str = "item"
) -> list[tuple[float, ...]]:
    """The rows of a list of ``size``-number lists (``what`` names them in the message).

    A row of another length is refused naming that row (``show="item"``) or the
    whole list (``show="list"``).
    """
    if not isinstance(value, list | tuple):
        raise ConfigError(field, f"must be a list of {what}, got {value!r}")
    rows = []
    for item in value:
        if not isinstance(item, list | tuple) or len(item) != size:
            shown = item if show == "item" else value
            raise ConfigError(field, f"must be a list of {what}, got {shown!r}")
        rows.append(tuple(to_number(field, v) for v in item))
    return rows


#: The list kinds of a key and their parsers.
LIST_KINDS: dict[str, Callable[[str, Any], Any]] = {
    "numbers": to_numbers,
    "ints": to_ints,
    "poses": to_poses,
}


_BINOPS: dict[type, Callable[[float, float], float]] = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
}


#: Longest ``pi`` expression a number may be written as (characters).
MAX_EXPRESSION = 200


def to_number(field: str, value: Any) -> float:
    """A finite float from a number or a ``pi`` expression string."""
    if isinstance(value, bool):
        raise ConfigError(field, f"must be a number, got {value!r}")
    if isinstance(value, int | float):
        out = float(value)
    elif isinstance(value, str):
        if len(value) > MAX_EXPRESSION:
            raise ConfigError(
                field, f"must be a number or a short expression in pi (at most "
                f"{MAX_EXPRESSION} characters), got {len(value)} characters",
            )  # fmt: skip
        try:
            out = float(_eval(ast.parse(value.strip(), mode="eval").body))
        except (
            SyntaxError, ValueError, ZeroDivisionError, KeyError, OverflowError, RecursionError,
            MemoryError,
        ):  # fmt: skip
            raise ConfigError(
                field, f"must be a number (or an expression in pi such as 'pi/4'), got {value!r}"
            ) from None
    else:
        raise ConfigError(field, f"must be a number, got {value!r}")
    if not math.isfinite(out):
        raise ConfigError(field, f"must be finite, got {value!r}")
    return out


def _eval(node: ast.AST) -> float:
    if isinstance(node, ast.Constant) and isinstance(node.value, int | float):
        if isinstance(node.value, bool):
            raise ValueError("bool")
        return float(node.value)
    if isinstance(node, ast.Name) and node.id == "pi":
        return math.pi
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub | ast.UAdd):
        x = _eval(node.operand)
        return -x if isinstance(node.op, ast.USub) else x
    if isinstance(node, ast.BinOp) and type(node.op) in _BINOPS:
        return _BINOPS[type(node.op)](_eval(node.left), _eval(node.right))
    raise ValueError("unsupported expression")


#: The parser of each kind of key but ``"choice"`` (which needs the key's choices).
PARSERS: dict[str, Callable[[str, Any], Any]] = {
    "number": to_number,
    "int": to_int,
    "bool": to_bool,
    "phase": to_phase,
    "optional": to_optional,
    "schedule": to_schedule,
    **LIST_KINDS,
}
