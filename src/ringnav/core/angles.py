"""Angle helpers: wrapping to (-pi, pi] and continuous (unwrapped) angle tracking."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

TWO_PI = 2.0 * np.pi


def wrap(angle: ArrayLike) -> NDArray[np.float64]:
    """Wrap angles to the half-open interval (-pi, pi].

    ``wrap(pi) == pi`` and ``wrap(-pi) == pi``, so the result is unique.
    """
    a = np.asarray(angle, dtype=np.float64)
    w = np.pi - np.mod(np.pi - a, TWO_PI)
    return np.asarray(w, dtype=np.float64)


def nearest_turn(wrapped: ArrayLike, previous: ArrayLike) -> NDArray[np.float64]:
    """Return ``wrapped + 2*pi*k`` with the integer ``k`` that lands nearest ``previous``.

    Used to keep an angle computed from ``atan2`` continuous along a run without
    ever integrating (and so drifting) the angle itself.
    """
    w = np.asarray(wrapped, dtype=np.float64)
    p = np.asarray(previous, dtype=np.float64)
    return np.asarray(w + TWO_PI * np.round((p - w) / TWO_PI), dtype=np.float64)
