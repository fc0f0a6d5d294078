"""Exceptions raised for bad user input."""

from __future__ import annotations


class ConfigError(ValueError):
    """A parameter or scenario value is outside what the model allows.

    The message always names the field, the offending value and what is allowed,
    so the CLI can print it as one line.
    """

    def __init__(self, field: str, message: str) -> None:
        self.field = field
        self.detail = message
        super().__init__(f"{field}: {message}")


def require_positive(field: str, value: float) -> None:
    """Raise :class:`ConfigError` unless ``value`` is a finite number > 0."""
    require_finite(field, value)
    if not value > 0:
        raise ConfigError(field, f"must be > 0, got {value!r}")


def require_nonnegative(field: str, value: float) -> None:
    """Raise :class:`ConfigError` unless ``value`` is a finite number >= 0."""
    require_finite(field, value)
    if not value >= 0:
        raise ConfigError(field, f"must be >= 0, got {value!r}")


def require_finite(field: str, value: float) -> None:
    """Raise :class:`ConfigError` unless ``value`` is a finite real number."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(field, f"must be a number, got {value!r}")
    if value != value or value in (float("inf"), float("-inf")):
        raise ConfigError(field, f"must be finite, got {value!r}")


def require_choice(field: str, value: object, choices: tuple[str, ...]) -> None:
    """Raise :class:`ConfigError` unless ``value`` is one of ``choices``."""
    if value not in choices:
        allowed = ", ".join(repr(c) for c in choices)
        raise ConfigError(field, f"must be one of {allowed}, got {value!r}")
