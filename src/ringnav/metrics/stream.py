"""The metrics of ``metrics.json`` streamed sample by sample, written once for every kernel.

:func:`ringnav.metrics.compute_metrics` reads a stored time series; the batch
kernels store none and accumulate the same metrics as the run advances. Each
step of that accumulation is one pure function below: plain arithmetic plus
:mod:`ringnav.core.elementary`, so the numpy kernel calls them on arrays (one value
per member) and the compiled kernels on floats (:func:`ringnav.core.elementary.rebind`).

The state of the accumulation is explicit, as a solver's state is:
:func:`metrics_init` makes a :class:`MetricsState`, :func:`metrics_update` takes
one and the sample's values and returns the next, :func:`finish_metrics` turns
the last into the row of :data:`STREAMED_METRICS`. The state is a named tuple of
floats (numba keeps it in registers); its fields are floats for one run, or
arrays with one value per member for the numpy kernel, and the update masks
itself with ``alive``, so a kernel's only choice is which samples to feed it.
This API is stable: the fleet kernel may adopt it as it is.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

from ringnav.core.elementary import atan2, floor, hypot, maximum, select, sin
from ringnav.metrics import METRIC_KEYS, RING_TOLERANCE, TRANSIENT_WINDOW

#: What :func:`finish_metrics` returns, in order: the metrics of ``metrics.json``
#: (``circulation`` coded +1 ccw, -1 cw, 0 none), ``diverged_at`` (the sample time
#: a run was stopped, NaN if it completed) and the ultimate bounds
#: ``ultimate_abs_e1``, ``ultimate_abs_sin_e3`` (largest over samples ``k >= n // 2``).
STREAMED_METRICS: tuple[str, ...] = (
    *(k for k in METRIC_KEYS if k != "status"),
    "diverged_at",
    "ultimate_abs_e1",
    "ultimate_abs_sin_e3",
)

PI = math.pi
TWO_PI = 2.0 * math.pi
NAN = math.nan
NEG_INF = -math.inf


def ring_error(x: Any, y: Any, cx: Any, cy: Any, rho: Any) -> Any:
    """``| distance from the centre - rho |``, m."""
    return abs(hypot(x - cx, y - cy) - rho)


def peaks(
    pk: tuple[Any, Any, Any, Any, Any, Any], v: Any, omega: Any, ae1: Any, ae2: Any, ae3: Any
) -> tuple[Any, Any, Any, Any, Any, Any]:
    """The running peaks ``pk`` of |v|, |omega|, |e1|, |e2|, |e3| and |e1| + |e2| after
    one sample."""
    return (
        maximum(pk[0], abs(v)),
        maximum(pk[1], abs(omega)),
        maximum(pk[2], ae1),
        maximum(pk[3], ae2),
        maximum(pk[4], ae3),
        maximum(pk[5], ae1 + ae2),
    )


def neumaier(total: Any, comp: Any, x: Any) -> tuple[Any, Any]:
    """``(total, compensation)`` after adding ``x >= 0``: Neumaier's compensated sum.

    ``total + comp`` is as exact as numpy's pairwise sum of the series.
    """
    tmp = total + x
    return tmp, comp + select(abs(total) >= x, (total - tmp) + x, (x - tmp) + total)


def unwrap_correction(angle: Any, previous: Any, corr: Any) -> Any:
    """The running correction of ``numpy.unwrap`` after one more angle, rad."""
    dd = angle - previous
    u = dd + PI
    ddmod = (u - TWO_PI * floor(u / TWO_PI)) - PI
    ddmod = select((ddmod == -PI) & (dd > 0.0), PI, ddmod)
    return select(abs(dd) >= PI, corr + (ddmod - dd), corr)


class MetricsState(NamedTuple):
    """What the streamed metrics carry from one sample to the next.

    Every field is a float (one run) or an array of floats (one per member).
    ``-inf`` marks a peak with no sample yet, NaN a value not yet known.
    """

    #: Running peaks of |v|, |omega|, |e1|, |e2|, |e3| and |e1| + |e2| (:func:`peaks`).
    pk_v: Any
    pk_w: Any
    pk_e1: Any
    pk_e2: Any
    pk_e3: Any
    pk_pos: Any
    #: Peaks of |e1| and |sin e3| over the samples ``k >= n // 2`` (the ultimate bounds).
    ult_e1: Any
    ult_s3: Any
    #: Neumaier totals and compensations of sum |e1| + |e2| and sum |e3| over the
    #: transient window (:func:`neumaier`).
    iae_pos: Any
    c_pos: Any
    iae_e3: Any
    c_e3: Any
    #: The last sample off the ring (-1: none yet; ``n``: the run was stopped).
    last_out: Any
    #: The polar angle at the first sample of the last tenth, the previous one and the
    #: running correction of ``numpy.unwrap`` (:func:`unwrap_correction`), rad.
    ang_first: Any
    ang_prev: Any
    corr: Any
    #: The time the run was stopped, s (NaN: it was not).
    died: Any
    #: |e1|, |e2|, |e3| and the ring error at the last sample (NaN until then).
    fe1: Any
    fe2: Any
    fe3: Any
    frerr: Any


class MetricsClock(NamedTuple):
    """Where a run of ``n`` periods of ``dt`` s switches the metrics on and off:
    ``half = n // 2`` (ultimate bounds from there) and ``tail`` (the first sample of
    the last tenth, swept angle from there); :func:`metrics_clock` makes it."""

    n: Any
    dt: Any
    half: Any
    tail: Any


class MetricsRing(NamedTuple):
    """The ring the metrics measure against: centre ``(cx, cy)`` and radius ``rho``, m,
    with the tolerance ``tol = RING_TOLERANCE rho`` (:func:`metrics_ring`)."""

    cx: Any
    cy: Any
    rho: Any
    tol: Any


def metrics_clock(n: Any, dt: Any) -> MetricsClock:
    """The :class:`MetricsClock` of ``n`` periods of ``dt`` s (``n + 1`` samples)."""
    n_samples = n + 1
    return MetricsClock(n, dt, n // 2, n_samples - max(2, n_samples // 10))


def metrics_ring(cx: Any, cy: Any, rho: Any) -> MetricsRing:
    """The :class:`MetricsRing` of centre ``(cx, cy)`` and radius ``rho``."""
    return MetricsRing(cx, cy, rho, RING_TOLERANCE * rho)


def metrics_init(zero: Any) -> MetricsState:
    """The state before the first sample; ``zero`` is ``0.0`` for one run or
    ``numpy.zeros(N)`` for ``N`` members (it gives every field its shape)."""
    neg = zero - math.inf
    nan = zero + NAN
    return MetricsState(
        neg, neg, neg, neg, neg, neg, neg, neg, zero, zero, zero, zero, zero - 1.0, zero,
        zero, zero, nan, nan, nan, nan, nan,
    )  # fmt: skip


def metrics_update(
    s: MetricsState,
    alive: Any,
    ok: Any,
    k: int,
    sample: tuple[Any, Any, Any, Any, Any, Any, Any],
    ring: MetricsRing,
    clock: MetricsClock,
) -> MetricsState:
    """The state after sample ``k`` (at ``t = k dt``) of a run ``alive`` until then.

    ``sample`` is ``(x, y, v, omega, e1, e2, e3)`` at that sample; ``ok`` says whether
    it is healthy (:func:`ringnav.batch.closed_loop.healthy`). A run that is not
    healthy here is stopped: ``died`` becomes ``t`` and ``last_out`` ``n``; a run
    stopped before is left as it is. ``k`` is the same for every member (a Python
    or numba int), so the windows (``k >= half``, ``t < TRANSIENT_WINDOW``,
    ``k >= tail``, ``k == n``) are plain branches in every kernel. It is
    :func:`metrics_every` and, in their windows, :func:`metrics_half`,
    :func:`metrics_transient`, :func:`metrics_tail` and :func:`metrics_last`; a
    kernel that must keep branches out of an inner loop (the SIMD block kernel)
    calls those parts itself, each in its window.
    """
    x, y, _, _, e1, e2, e3 = sample
    live = alive & ok
    ae1, ae2, ae3 = abs(e1), abs(e2), abs(e3)
    s = metrics_every(s, alive, ok, k, sample, ring, clock)
    if k >= clock.half:
        s = metrics_half(s, live, ae1, abs(sin(e3)))
    if k * clock.dt < TRANSIENT_WINDOW:
        s = metrics_transient(s, live, ae1, ae2, ae3)
    if k >= clock.tail:
        s = metrics_tail(s, live, atan2(y - ring.cy, x - ring.cx), k == clock.tail)
    if k == clock.n:
        rerr = ring_error(x, y, ring.cx, ring.cy, ring.rho)
        s = metrics_last(s, live, (ae1, ae2, ae3, rerr))
    return s


def metrics_every(
    s: MetricsState,
    alive: Any,
    ok: Any,
    k: int,
    sample: tuple[Any, Any, Any, Any, Any, Any, Any],
    ring: MetricsRing,
    clock: MetricsClock,
) -> MetricsState:
    """The part of :func:`metrics_update` of every sample: the stop, the peaks and the
    last sample off the ring."""
    x, y, v, om, e1, e2, e3 = sample
    live = alive & ok
    pk = peaks(
        (s.pk_v, s.pk_w, s.pk_e1, s.pk_e2, s.pk_e3, s.pk_pos), v, om, abs(e1), abs(e2), abs(e3)
    )
    rerr = ring_error(x, y, ring.cx, ring.cy, ring.rho)
    outside = select(rerr < ring.tol, s.last_out, k)
    return MetricsState(
        select(live, pk[0], s.pk_v), select(live, pk[1], s.pk_w), select(live, pk[2], s.pk_e1),
        select(live, pk[3], s.pk_e2), select(live, pk[4], s.pk_e3),
        select(live, pk[5], s.pk_pos), s.ult_e1, s.ult_s3, s.iae_pos, s.c_pos, s.iae_e3,
        s.c_e3, select(alive, select(ok, outside, clock.n), s.last_out), s.ang_first,
        s.ang_prev, s.corr, select(alive, select(ok, s.died, k * clock.dt), s.died), s.fe1,
        s.fe2, s.fe3, s.frerr,
    )  # fmt: skip


def metrics_half(s: MetricsState, live: Any, ae1: Any, as3: Any) -> MetricsState:
    """The ultimate bounds after a sample ``k >= n // 2`` with |e1| = ``ae1`` and
    |sin e3| = ``as3``."""
    return MetricsState(
        s.pk_v, s.pk_w, s.pk_e1, s.pk_e2, s.pk_e3, s.pk_pos,
        select(live, maximum(s.ult_e1, ae1), s.ult_e1),
        select(live, maximum(s.ult_s3, as3), s.ult_s3), s.iae_pos, s.c_pos, s.iae_e3, s.c_e3,
        s.last_out, s.ang_first, s.ang_prev, s.corr, s.died, s.fe1, s.fe2, s.fe3, s.frerr,
    )  # fmt: skip


def metrics_transient(s: MetricsState, live: Any, ae1: Any, ae2: Any, ae3: Any) -> MetricsState:
    """The two integrals after a sample inside the transient window."""
    tot, comp = neumaier(s.iae_pos, s.c_pos, ae1 + ae2)
    tot3, comp3 = neumaier(s.iae_e3, s.c_e3, ae3)
    return MetricsState(
        s.pk_v, s.pk_w, s.pk_e1, s.pk_e2, s.pk_e3, s.pk_pos, s.ult_e1, s.ult_s3,
        select(live, tot, s.iae_pos), select(live, comp, s.c_pos),
        select(live, tot3, s.iae_e3), select(live, comp3, s.c_e3), s.last_out, s.ang_first,
        s.ang_prev, s.corr, s.died, s.fe1, s.fe2, s.fe3, s.frerr,
    )  # fmt: skip


def metrics_tail(s: MetricsState, live: Any, ang: Any, first: bool) -> MetricsState:
    """The swept angle after a sample of the last tenth at polar angle ``ang``
    (``first``: its first sample)."""
    ang_first, corr = s.ang_first, s.corr
    if first:
        ang_first = select(live, ang, ang_first)
    else:
        corr = select(live, unwrap_correction(ang, s.ang_prev, corr), corr)
    return MetricsState(
        s.pk_v, s.pk_w, s.pk_e1, s.pk_e2, s.pk_e3, s.pk_pos, s.ult_e1, s.ult_s3, s.iae_pos,
        s.c_pos, s.iae_e3, s.c_e3, s.last_out, ang_first, select(live, ang, s.ang_prev), corr,
        s.died, s.fe1, s.fe2, s.fe3, s.frerr,
    )  # fmt: skip


def metrics_last(s: MetricsState, live: Any, final: tuple[Any, Any, Any, Any]) -> MetricsState:
    """The final errors after the last sample: ``final`` is |e1|, |e2|, |e3| and the
    ring error there (NaN for a run stopped before)."""
    return MetricsState(
        s.pk_v, s.pk_w, s.pk_e1, s.pk_e2, s.pk_e3, s.pk_pos, s.ult_e1, s.ult_s3, s.iae_pos,
        s.c_pos, s.iae_e3, s.c_e3, s.last_out, s.ang_first, s.ang_prev, s.corr, s.died,
        select(live, final[0], NAN), select(live, final[1], NAN), select(live, final[2], NAN),
        select(live, final[3], NAN),
    )  # fmt: skip


def finish_metrics(s: MetricsState, clock: MetricsClock) -> tuple[Any, ...]:
    """The metrics of a run from its last :class:`MetricsState`, in the order of
    :data:`STREAMED_METRICS` (peaks with no sample, integrals of a run stopped inside
    the transient window and bounds of a stopped run are NaN)."""
    n, dt = clock.n, clock.dt
    died = s.died
    completed = died != died  # NaN
    early = died < TRANSIENT_WINDOW
    swept = (s.ang_prev + s.corr) - s.ang_first
    moved = (abs(swept) < math.inf) & (swept != 0.0)
    last_out = s.last_out
    return (
        select(s.pk_v > NEG_INF, s.pk_v, NAN),
        select(s.pk_w > NEG_INF, s.pk_w, NAN),
        select(s.pk_e1 > NEG_INF, s.pk_e1, NAN),
        select(s.pk_e2 > NEG_INF, s.pk_e2, NAN),
        select(s.pk_e3 > NEG_INF, s.pk_e3, NAN),
        select(s.pk_pos > NEG_INF, s.pk_pos, NAN),
        select(early, NAN, (s.iae_pos + s.c_pos) * dt),
        select(early, NAN, (s.iae_e3 + s.c_e3) * dt),
        s.fe1,
        s.fe2,
        s.fe3,
        s.frerr,
        select(last_out < 0, 0.0, select(last_out + 1 <= n, (last_out + 1) * dt, NAN)),
        select(completed & moved, select(swept > 0.0, 1.0, -1.0), 0.0),
        died,
        select(completed & (s.ult_e1 > NEG_INF), s.ult_e1, NAN),
        select(completed & (s.ult_s3 > NEG_INF), s.ult_s3, NAN),
    )
