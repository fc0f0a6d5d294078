"""Matched disturbances d = (d1, d2) of (1)-(3), bounded as in Assumption 1.

Each disturbance is a frozen dataclass and a pure function of time:
``d(t)`` returns an array of shape ``t.shape + (2,)``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from numbers import Real
from typing import Any, Protocol

import numpy as np

from ringnav.core.elementary import clip, floor, sin
from ringnav.core.errors import ConfigError, require_finite, require_nonnegative, require_positive
from ringnav.core.limits import VALUE_BYTES, ceil_count, check_table
from ringnav.references.base import FloatArray


def sinusoid(amplitude: Any, frequency: Any, phase: Any, t: Any) -> Any:
    """``amplitude * sin(frequency * t + phase)`` (floats or arrays), as :class:`Sinusoidal`."""
    return amplitude * sin(frequency * t + phase)


def hold_index(t: Any, hold: Any, last: Any) -> Any:
    """Row of a piecewise-constant table held ``hold`` s per row at time ``t``, in ``[0, last]``."""
    return clip(floor(t / hold), 0, last)


class Disturbance(Protocol):
    """A matched disturbance: a function of time with a known bound."""

    def __call__(self, t: float | FloatArray) -> FloatArray:
        """``(d1, d2)`` at ``t``, shape ``np.shape(t) + (2,)``."""
        ...

    def channel_bounds(self) -> tuple[float, float]:
        """Upper bounds of ``|d1|`` and ``|d2|`` (used for the residual set of (34))."""
        ...


@dataclass(frozen=True, slots=True)
class NoDisturbance:
    """``d = 0``: the nominal case of Fig. 2."""

    def __call__(self, t: float | FloatArray) -> FloatArray:
        """Zeros."""
        return np.zeros((*np.shape(t), 2))

    def channel_bounds(self) -> tuple[float, float]:
        """Both zero."""
        return (0.0, 0.0)


@dataclass(frozen=True, slots=True, kw_only=True)
class Sinusoidal:
    """``d_i(t) = amplitude_i * sin(frequency_i * t + phase_i)`` for i = 1, 2.

    Fig. 3 of the paper is ``d1 = 0.25 sin(0.5 t)``, ``d2 = 0.15 cos(0.7 t)``:
    amplitudes (0.25, 0.15), frequencies (0.5, 0.7) rad/s, phases (0, pi/2).

    Parameters
    ----------
    amplitude : (float, float)
        m/s for d1, rad/s for d2 (>= 0).
    frequency : (float, float)
        rad/s (>= 0).
    phase : (float, float)
        rad.
    """

    amplitude: tuple[float, float]
    frequency: tuple[float, float]
    phase: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        for i in range(2):
            require_nonnegative(f"d{i + 1}_amplitude", self.amplitude[i])
            require_nonnegative(f"d{i + 1}_frequency", self.frequency[i])
            require_finite(f"d{i + 1}_phase", self.phase[i])

    def __call__(self, t: float | FloatArray) -> FloatArray:
        """Both channels at ``t``."""
        tt = np.asarray(t, dtype=np.float64)[..., None]
        a = np.asarray(self.amplitude)
        w = np.asarray(self.frequency)
        p = np.asarray(self.phase)
        return np.asarray(sinusoid(a, w, p, tt))

    def channel_bounds(self) -> tuple[float, float]:
        """The amplitudes."""
        return (float(self.amplitude[0]), float(self.amplitude[1]))


@dataclass(frozen=True, slots=True, kw_only=True)
class PiecewiseConstantRandom:
    """Bounded random steps: each ``hold`` seconds, each channel draws uniformly in ``[-b, b]``.

    The draws come from ``numpy.random.default_rng(seed)``, so a seed replays the
    same signal exactly. Values are tabulated up to ``horizon`` seconds; past it
    the last value is held.

    Parameters
    ----------
    bound : (float, float)
        Per-channel bound, m/s and rad/s (>= 0).
    hold : float
        Step duration, s (> 0).
    seed : int
        Seed of the generator (>= 0).
    horizon : float
        Length of the table, s (> 0); the scenario sets it to ``sim.t_final``.
    """

    bound: tuple[float, float]
    hold: float
    seed: int
    horizon: float
    _table: FloatArray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        for i in range(2):
            require_nonnegative(f"d{i + 1}_amplitude", self.bound[i])
        require_positive("hold", self.hold)
        require_positive("horizon", self.horizon)
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ConfigError("seed", f"must be an integer >= 0, got {self.seed!r}")
        n = ceil_count("hold", self.horizon / self.hold) + 1
        check_table("hold", n * 2 * VALUE_BYTES, f"{self.hold!r} s over {self.horizon!r} s")
        rng = np.random.default_rng(self.seed)
        table = rng.uniform(-1.0, 1.0, size=(n, 2)) * np.asarray(self.bound)
        object.__setattr__(self, "_table", table)

    def __call__(self, t: float | FloatArray) -> FloatArray:
        """The held value of the interval containing ``t``."""
        k = hold_index(np.asarray(t, dtype=np.float64), self.hold, self._table.shape[0] - 1)
        k = np.asarray(k).astype(np.int64)
        return np.asarray(self._table[k])

    def channel_bounds(self) -> tuple[float, float]:
        """The per-channel bounds."""
        return (float(self.bound[0]), float(self.bound[1]))


@dataclass(frozen=True, slots=True, kw_only=True)
class FunctionDisturbance:
    """A user function ``f(t) -> (d1, d2)`` with its declared bounds.

    ``f`` must accept a float and return two finite numbers; it is evaluated at
    every integrator stage, so it should be cheap and deterministic. An
    exception raised by ``f``, or anything but two finite numbers returned by
    it, becomes a :class:`ConfigError` on ``disturbance.function`` naming the
    function and the time.

    Parameters
    ----------
    function : callable
        ``f(t) -> (d1, d2)``, m/s and rad/s.
    bound : (float, float)
        Declared bounds of ``|d1|`` and ``|d2|`` (>= 0).
    name : str
        How errors name the function (default ``module:qualname``).
    """

    function: Callable[[float], tuple[float, float]]
    bound: tuple[float, float]
    name: str = ""

    def __post_init__(self) -> None:
        if not callable(self.function):
            raise ConfigError("function", "must be callable as f(t) -> (d1, d2)")
        for i in range(2):
            require_nonnegative(f"d{i + 1}_amplitude", self.bound[i])
        if not self.name:
            fn = self.function
            module = getattr(fn, "__module__", None) or "?"
            attr = getattr(fn, "__qualname__", None) or type(fn).__qualname__
            object.__setattr__(self, "name", f"{module}:{attr}")

    def __call__(self, t: float | FloatArray) -> FloatArray:
        """Evaluate ``f`` at each time."""
        tt = np.asarray(t, dtype=np.float64)
        flat = [self._at(float(ti)) for ti in tt.ravel()]
        out = np.stack(flat) if flat else np.zeros((0, 2))
        return out.reshape((*tt.shape, 2))

    def _at(self, t: float) -> FloatArray:
        try:
            value = self.function(t)
        except Exception as exc:
            raise ConfigError(
                "disturbance.function",
                f"{self.name} raised {type(exc).__name__}: {_short(exc)} at t = {t!r}",
            ) from None
        try:
            items = list(value)
        except TypeError:
            items = []
        ok = len(items) == 2 and all(
            isinstance(v, Real) and not isinstance(v, bool) and math.isfinite(v) for v in items
        )
        if not ok:
            raise ConfigError(
                "disturbance.function",
                f"{self.name} returned {_short(value)} at t = {t!r}; "
                "must return two finite numbers (d1, d2)",
            )
        return np.asarray(items, dtype=np.float64)

    def channel_bounds(self) -> tuple[float, float]:
        """The declared bounds."""
        return (float(self.bound[0]), float(self.bound[1]))


def _short(obj: object, width: int = 80) -> str:
    """``repr``/``str`` of ``obj`` on one line, cut to ``width`` characters."""
    text = (str(obj) if isinstance(obj, BaseException) else repr(obj)).replace("\n", " ")
    return text if len(text) <= width else text[: width - 3] + "..."
