"""What a plotted signal needs before it is drawn: decimation and the chattering test.

A sampled sliding-mode input with the explicit sign switches by ``2 ks`` every
sample; drawn as a line it fills a solid band and hides its mean. Such a signal
is drawn as a moving mean and its moving min-max envelope over a short time
window instead (:func:`chatter_window`, :func:`moving_band`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import maximum_filter1d, minimum_filter1d

#: Plotted points per curve; longer signals are reduced to their min/max envelope.
MAX_POINTS = 3000

#: Time window of the moving mean and envelope of a chattering input, s.
CHATTER_WINDOW = 0.05

#: Largest step of the moving mean, as a fraction of the signal's range (sets the window).
MEAN_STEP = 0.004

#: A signal chatters when its increments change sign at more than this fraction of samples.
CHATTER_FRACTION = 0.25


def envelope(
    t: np.ndarray, y: np.ndarray, max_points: int = MAX_POINTS
) -> tuple[np.ndarray, np.ndarray]:
    """Reduce ``(t, y)`` to at most ``max_points`` keeping each bucket's min and max.

    A chattering input then still shows its full band, and figures of hour-long
    runs render in a fraction of a second.
    """
    n = y.size
    if n <= max_points:
        return t, y
    size = int(np.ceil(2 * n / max_points))
    m = n // size
    yb = y[: m * size].reshape(m, size)
    tb = t[: m * size].reshape(m, size)
    lo, hi = np.nanargmin(yb, axis=1), np.nanargmax(yb, axis=1)
    first = np.minimum(lo, hi)
    second = np.maximum(lo, hi)
    rows = np.arange(m)
    tt = np.column_stack((tb[rows, first], tb[rows, second])).ravel()
    yy = np.column_stack((yb[rows, first], yb[rows, second])).ravel()
    return np.append(tt, t[m * size :]), np.append(yy, y[m * size :])


def alternation(y: np.ndarray) -> float:
    """Fraction of samples at which ``y``'s increment reverses sign.

    Only increments above 0.1 % of ``y``'s range count, so rounding noise on a
    flat signal is not chattering. A smooth signal scores near 0 (its increments
    reverse only at extrema); a period-2 chattering cycle scores near 1.
    """
    y = np.asarray(y, dtype=np.float64)
    y = y[np.isfinite(y)]
    if y.size < 3:
        return 0.0
    d = np.diff(y)
    big = np.abs(d) > 1e-3 * float(np.ptp(y))
    flips = (d[:-1] * d[1:] < 0) & big[:-1] & big[1:]
    return float(np.mean(flips))


def chatters(y: np.ndarray) -> bool:
    """True when ``y`` chatters (:func:`alternation` above :data:`CHATTER_FRACTION`)."""
    return alternation(y) > CHATTER_FRACTION


def _centred_mean(y: np.ndarray, n: int) -> np.ndarray:
    """Mean over the ``n`` samples centred on each sample; the window shrinks at the ends.

    Non-finite samples (a diverged run) are left out; a window with none is NaN.
    """
    ok = np.isfinite(y)
    c = np.concatenate(([0.0], np.cumsum(np.where(ok, y, 0.0))))
    m = np.concatenate(([0], np.cumsum(ok)))
    k = np.arange(y.size)
    lo = np.maximum(0, k - n // 2)
    hi = np.minimum(y.size, k + n - n // 2)
    count = m[hi] - m[lo]
    with np.errstate(invalid="ignore", divide="ignore"):
        mean: np.ndarray = np.where(count > 0, (c[hi] - c[lo]) / count, np.nan)
    return mean


@dataclass(frozen=True, slots=True, kw_only=True)
class Band:
    """A moving mean and min-max envelope of a signal, decimated for plotting.

    Attributes
    ----------
    t : array
        Times of the plotted points, s.
    mean, lo, hi : array
        Moving mean, minimum and maximum at those times (the signal's unit).
    window : float
        Length of the moving window, s.
    samples : int
        Samples in the window.
    """

    t: np.ndarray
    mean: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    window: float
    samples: int


def chatter_window(t: np.ndarray, y: np.ndarray, window: float = CHATTER_WINDOW) -> int:
    """Samples in the moving window of a chattering ``y``, chosen from the data.

    At least ``window`` seconds, then long enough that the mean of a signal
    switching across its band moves in steps (band / samples) of at most
    :data:`MEAN_STEP` of ``y``'s range, and at most a twentieth of the run. At
    least 4 samples and even, so a period-2 chattering cycle averages out exactly.
    """
    dt = float(np.median(np.diff(t))) if t.size > 1 else 0.0
    n = max(4, round(window / dt)) if dt > 0 else 4
    finite = y[np.isfinite(y)]
    if finite.size > 1:
        band = float(np.median(np.abs(np.diff(finite))))
        span = float(np.ptp(finite))
        if span > 0:
            n = max(n, int(np.ceil(band / (MEAN_STEP * span))))
    n = min(n, max(4, y.size // 20))
    return n + n % 2


def moving_band(
    t: np.ndarray, y: np.ndarray, window: float = CHATTER_WINDOW, max_points: int = MAX_POINTS
) -> Band:
    """The moving mean and envelope of ``y`` (window: :func:`chatter_window`), decimated.

    The window is centred; the decimation keeps each bucket's mean at its centre
    and the bucket's extreme envelope values, so no excursion is hidden.
    """
    t = np.asarray(t, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    n = min(chatter_window(t, y, window), max(1, y.size))
    mean = _centred_mean(y, n)
    lo = minimum_filter1d(y, n, mode="nearest")
    hi = maximum_filter1d(y, n, mode="nearest")
    samples = n
    dt = float(np.median(np.diff(t))) if t.size > 1 else 0.0
    size = int(np.ceil(y.size / max_points))
    if size > 1:
        m = y.size // size
        cut = m * size
        mid = size // 2
        t = np.append(t[:cut].reshape(m, size)[:, mid], t[cut:])
        mean = np.append(mean[:cut].reshape(m, size)[:, mid], mean[cut:])
        lo = np.append(lo[:cut].reshape(m, size).min(axis=1), lo[cut:])
        hi = np.append(hi[:cut].reshape(m, size).max(axis=1), hi[cut:])
    return Band(t=t, mean=mean, lo=lo, hi=hi, window=samples * dt, samples=samples)
