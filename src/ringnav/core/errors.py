"""Exceptions raised for bad user input."""

from __future__ import annotations

import dataclasses
import importlib
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from string import Template
from types import ModuleType


class ConfigError(ValueError):
    """A parameter or scenario value is outside what the model allows.

    The message always names the field, the offending value and what is allowed,
    so the CLI can print it as one line.

    A model names its own fields bare (``rho: must be > 0``); where the message
    also names another of its fields, it writes that one as ``$name`` and lists
    it in ``mentions`` (``ConfigError("dt", "must be <= $t_final = 1", mentions=("t_final",))``
    reads ``dt: must be <= t_final = 1``), so that :func:`prefixed` can turn both
    into scenario keys (``sim.dt: must be <= sim.t_final = 1``).
    """

    def __init__(self, field: str, message: str, *, mentions: Sequence[str] = ()) -> None:
        self.field = field
        self.template = message
        self.mentions = tuple(mentions)
        self.detail = _fill(message, {name: name for name in self.mentions})
        super().__init__(f"{field}: {self.detail}")

    def renamed(self, key: Callable[[str], str | None]) -> ConfigError:
        """The same error (same class) with its field and mentions named by ``key``.

        ``key(name)`` is the new name of a field, or ``None`` to keep it.
        """
        field = key(self.field) or self.field
        names = {name: key(name) or name for name in self.mentions}
        return type(self)(field, _fill(self.template, names))


def _fill(template: str, names: Mapping[str, str]) -> str:
    return Template(template).safe_substitute(names) if names else template


@contextmanager
def prefixed(section: str, rename: Mapping[str, str] | None = None) -> Iterator[None]:
    """Re-raise a :class:`ConfigError` that names a bare field as ``section.field``.

    Models name their own fields (``rho: must be > 0, got -1``); whoever builds a
    model from scenario keys adds the section (``reference.rho: ...``). ``rename``
    maps a model's field to its key where the two differ (``{"rate": "mu"}``); a
    key with a dot is a whole key of another section (``{"horizon": "sim.t_final"}``).
    The fields the message mentions (:class:`ConfigError`) are named the same way.
    An error that already names a ``section.key`` passes unchanged.
    """
    table = rename or {}

    def key(name: str) -> str:
        out = table.get(name, name)
        return out if "." in out else f"{section}.{out}"

    with _keyed(key):
        yield


@contextmanager
def renamed(keys: Mapping[str, str]) -> Iterator[None]:
    """Re-raise a :class:`ConfigError` whose bare field is one of ``keys`` as ``keys[field]``.

    For a call that spans sections, such as a simulation, which may refuse its
    ``method`` (``sim.method``) or its law's ``sign`` (``controller.sign``).
    Other fields pass unchanged, as does an error that already names a
    ``section.key``; the mentions of the message are renamed the same way.
    """
    with _keyed(keys.get):
        yield


@contextmanager
def _keyed(key: Callable[[str], str | None]) -> Iterator[None]:
    try:
        yield
    except ConfigError as exc:
        names = (exc.field, *exc.mentions)
        if "." in exc.field or all(key(name) is None for name in names):
            raise
        raise exc.renamed(key) from None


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


def require_fields(
    obj: object,
    *,
    positive: Sequence[str] = (),
    nonnegative: Sequence[str] = (),
    finite: Sequence[str] = (),
    optional: Sequence[str] = (),
) -> None:
    """Check the named fields of the dataclass ``obj``, in the order they are declared.

    Each name in ``positive`` gets :func:`require_positive`, in ``nonnegative``
    :func:`require_nonnegative`, in ``finite`` :func:`require_finite`; a field
    named in ``optional`` may also be ``None`` (then it is not checked). The
    first field that fails raises its :class:`ConfigError`. A name that is not
    a field of ``obj`` is a programming error (:class:`TypeError`).
    """
    rules: dict[str, Callable[[str, float], None]] = {}
    for names, check in (
        (finite, require_finite),
        (nonnegative, require_nonnegative),
        (positive, require_positive),
    ):
        rules.update(dict.fromkeys(names, check))
    declared = [f.name for f in dataclasses.fields(obj)]  # type: ignore[arg-type]
    unknown = sorted((set(rules) | set(optional)) - set(declared))
    if unknown:
        raise TypeError(f"{type(obj).__name__} has no fields {unknown}")
    for name in declared:
        value = getattr(obj, name)
        if name in rules and not (value is None and name in optional):
            rules[name](name, value)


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
