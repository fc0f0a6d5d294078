"""Exceptions raised for bad user input."""

from __future__ import annotations

import importlib
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from types import ModuleType


class ConfigError(ValueError):
    """A parameter or scenario value is outside what the model allows.

    The message always names the field, the offending value and what is allowed,
    so the CLI can print it as one line.
    """

    def __init__(self, field: str, message: str) -> None:
        self.field = field
        self.detail = message
        super().__init__(f"{field}: {message}")


@contextmanager
def prefixed(section: str, rename: Mapping[str, str] | None = None) -> Iterator[None]:
    """Re-raise a :class:`ConfigError` that names a bare field as ``section.field``.

    Models name their own fields (``rho: must be > 0, got -1``); whoever builds a
    model from scenario keys adds the section (``reference.rho: ...``). ``rename``
    maps a model's field to its key where the two differ (``{"rate": "mu"}``). An
    error that already names a ``section.key`` passes unchanged.
    """
    try:
        yield
    except ConfigError as exc:
        if "." in exc.field:
            raise
        name = (rename or {}).get(exc.field, exc.field)
        raise ConfigError(f"{section}.{name}", exc.detail) from None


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


class MissingExtraError(ConfigError):
    """An optional dependency that a requested feature needs is not installed."""


def require_extra(
    module: str, extra: str, *, field: str = "extra", feature: str | None = None
) -> ModuleType:
    """Import the optional dependency ``module``, or say which extra installs it.

    Parameters
    ----------
    module : str
        Dotted name of the module to import, e.g. ``"mujoco"`` or ``"rosbags.rosbag2"``.
    extra : str
        The ringnav extra that provides it (``physics``, ``ros``, ``fast``, ``sweep``).
    field : str
        What the error is about: the scenario key or option that asked for it.
    feature : str, optional
        What needs it, for the message (default: the module's name, quoted).

    Returns
    -------
    module
        The imported module.

    Raises
    ------
    MissingExtraError
        One line: ``"{field}: {feature} needs the optional extra: pip install 'ringnav[{extra}]'"``.
    """
    try:
        return importlib.import_module(module)
    except ImportError:
        what = feature if feature is not None else repr(module.partition(".")[0])
        raise MissingExtraError(
            field, f"{what} needs the optional extra: pip install 'ringnav[{extra}]'"
        ) from None
