"""The metrics of ``metrics.json`` streamed sample by sample, written once for every kernel.

:func:`ringnav.metrics.compute_metrics` reads a stored time series; the batch
kernels store none and accumulate the same metrics as the run advances. Each
step of that accumulation is one pure function below: plain arithmetic plus
:mod:`ringnav.core.elementary`, so the numpy kernel calls them on arrays (one value
per member) and the compiled kernels on floats (:func:`ringnav.core.elementary.rebind`).
A kernel only decides *when* to call them (which samples, which members are
still alive).
"""

from __future__ import annotations

import math
from typing import Any

from ringnav.core.elementary import floor, hypot, maximum, select
from ringnav.metrics import METRIC_KEYS, TRANSIENT_WINDOW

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
    pk_v: Any, pk_w: Any, pk_e1: Any, pk_e2: Any, pk_e3: Any, pk_pos: Any,
    v: Any, omega: Any, ae1: Any, ae2: Any, ae3: Any,
) -> tuple[Any, Any, Any, Any, Any, Any]:  # fmt: skip
    """The running peaks of |v|, |omega|, |e1|, |e2|, |e3| and |e1| + |e2| after one sample."""
    return (
        maximum(pk_v, abs(v)),
        maximum(pk_w, abs(omega)),
        maximum(pk_e1, ae1),
        maximum(pk_e2, ae2),
        maximum(pk_e3, ae3),
        maximum(pk_pos, ae1 + ae2),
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


def finish_metrics(
    pk: tuple[Any, Any, Any, Any, Any, Any],
    ultimate: tuple[Any, Any],
    iae: tuple[Any, Any, Any, Any],
    final: tuple[Any, Any, Any, Any],
    last_out: Any,
    swept: Any,
    died: Any,
    n: Any,
    dt: Any,
) -> tuple[Any, ...]:
    """The metrics of a run, in the order of :data:`STREAMED_METRICS`.

    ``pk``: the six peaks of :func:`peaks` (``-inf``: no sample). ``ultimate``:
    the peaks of |e1| and |sin e3| over the second half. ``iae``: totals and
    compensations of the two integrals over the transient window. ``final``:
    |e1|, |e2|, |e3| and the radius error at the last sample. ``last_out``: the
    last sample off the ring (-1: none; ``n``: the run was stopped). ``swept``:
    the polar angle swept over the last tenth. ``died``: the time the run was
    stopped (NaN: it completed). ``n`` periods of ``dt`` s.
    """
    completed = died != died  # NaN
    early = died < TRANSIENT_WINDOW
    moved = (abs(swept) < math.inf) & (swept != 0.0)
    return (
        select(pk[0] > NEG_INF, pk[0], NAN),
        select(pk[1] > NEG_INF, pk[1], NAN),
        select(pk[2] > NEG_INF, pk[2], NAN),
        select(pk[3] > NEG_INF, pk[3], NAN),
        select(pk[4] > NEG_INF, pk[4], NAN),
        select(pk[5] > NEG_INF, pk[5], NAN),
        select(early, NAN, (iae[0] + iae[1]) * dt),
        select(early, NAN, (iae[2] + iae[3]) * dt),
        final[0],
        final[1],
        final[2],
        final[3],
        select(last_out < 0, 0.0, select(last_out + 1 <= n, (last_out + 1) * dt, NAN)),
        select(completed & moved, select(swept > 0.0, 1.0, -1.0), 0.0),
        died,
        select(completed & (ultimate[0] > NEG_INF), ultimate[0], NAN),
        select(completed & (ultimate[1] > NEG_INF), ultimate[1], NAN),
    )
