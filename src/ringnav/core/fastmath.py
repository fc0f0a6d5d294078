"""Elementary functions for compiled scalar code, accurate to 1 ulp.

sin and cos share one Cody-Waite reduction by pi/2 and fdlibm's kernels;
atan2 is Cephes' rational approximation; wrap avoids ``fmod``. They are plain
Python on floats, with no library call and no data-dependent branch that LLVM
cannot turn into a select, so that a loop over them vectorizes once numba
compiles them (about three times faster than the C library's when compiled).
:mod:`ringnav.core.elementary` binds them into the model formulas of the compiled
kernels; checked against ``math`` in ``tests/batch/test_batch_kernels.py``.
"""

from __future__ import annotations

import math

PI = math.pi
TWO_PI = 2.0 * math.pi

#: The accuracy contract of every backend: the largest ``|x|`` for which
#: :func:`fast_sincos` is accurate (its reduction by pi/2 is exact while the
#: quotient fits the 33 bits of ``_PIO2_1``, up to about 1.6e6). Every engine
#: marks a run diverged once its speed ``|v|`` or the heading's reach over one
#: control period, ``|theta| + dt |omega|``, is not below it
#: (:func:`ringnav.batch.closed_loop.healthy`), so that all agree on the status.
ARGUMENT_BOUND = 1.0e6

_TWO_OVER_PI = 0.63661977236758134308
_PIO2_1 = 1.57079632673412561417e00
_PIO2_2 = 6.07710050630396597660e-11
_PIO2_3 = 2.02226624871116645580e-21
_S1, _S2, _S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04
_S4, _S5, _S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
_C1, _C2, _C3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
_C4, _C5, _C6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11
_P0, _P1, _P2 = -8.750608600031904122785e-1, -1.615753718733365076637e1, -7.500855792314704667340e1
_P3, _P4 = -1.228866684490136173410e2, -6.485021904942025371773e1
_Q0, _Q1, _Q2 = 2.485846490142306297962e1, 1.650270098316988542046e2, 4.328810604912902668951e2
_Q3, _Q4 = 4.853903996359136964868e2, 1.945506571482613964425e2
_MOREBITS = 6.123233995736765886130e-17
_T3P8 = 2.41421356237309504880


def fast_sincos(x):  # type: ignore[no-untyped-def]
    """``(sin x, cos x)`` to 1 ulp for ``|x|`` below :data:`ARGUMENT_BOUND` (wrong beyond)."""
    q = math.floor(x * _TWO_OVER_PI + 0.5)
    r = ((x - q * _PIO2_1) - q * _PIO2_2) - q * _PIO2_3
    z = r * r
    sp = r + (z * r) * (_S1 + z * (_S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6)))))
    hz = 0.5 * z
    w = 1.0 - hz
    poly = z * (_C1 + z * (_C2 + z * (_C3 + z * (_C4 + z * (_C5 + z * _C6)))))
    cp = w + (((1.0 - w) - hz) + z * poly)
    # Quadrant without branches (they mispredict when members are interleaved):
    # n = 0: (s, c); 1: (c, -s); 2: (-s, -c); 3: (-c, s). Multiplying by +-1 is exact.
    n = int(q) & 3
    swap = (n & 1) == 1
    first = cp if swap else sp
    second = sp if swap else cp
    return first * (1.0 - (n & 2)), second * (1.0 - ((n + 1) & 2))


def _atan2_finish(y, x, u, base, extra, t):  # type: ignore[no-untyped-def]
    """``atan2(y, x)`` from ``u = y / x`` and the reduced argument ``t`` of ``|u|``."""
    z = t * t
    p = (((_P0 * z + _P1) * z + _P2) * z + _P3) * z + _P4
    qq = ((((z + _Q0) * z + _Q1) * z + _Q2) * z + _Q3) * z + _Q4
    r = base + ((t * (z * p / qq) + t) + extra)
    if u < 0.0:
        r = -r
    if x < 0.0:
        r = r + PI if math.copysign(1.0, y) > 0.0 else r - PI
    return r


def _atan2_axis(y, x):  # type: ignore[no-untyped-def]
    """``atan2(y, 0)`` (``x`` is a zero of either sign)."""
    if y == 0.0:
        return math.copysign(PI, y) if math.copysign(1.0, x) < 0.0 else math.copysign(0.0, y)
    return math.copysign(0.5 * PI, y)


def fast_atan2(y, x):  # type: ignore[no-untyped-def]
    """``atan2(y, x)`` to 1 ulp (finite arguments)."""
    if x == 0.0:
        return _atan2_axis(y, x)
    u = y / x
    a = abs(u)
    if a > _T3P8:
        base = 0.5 * PI
        extra = _MOREBITS
        t = -1.0 / a
    elif a <= 0.66:
        base = 0.0
        extra = 0.0
        t = a
    else:
        base = 0.25 * PI
        extra = 0.5 * _MOREBITS
        t = (a - 1.0) / (a + 1.0)
    return _atan2_finish(y, x, u, base, extra, t)


def lanes_atan2(y, x):  # type: ignore[no-untyped-def]
    """:func:`fast_atan2`, bit for bit, for a loop over SIMD lanes.

    There every branch is evaluated and selected; here the three reductions share
    one division (``a / 1`` is ``a`` exactly) instead of two. (A lone member's
    dependent chain is shorter with :func:`fast_atan2`, which divides only where
    its branch needs it.)
    """
    u = y / (1.0 if x == 0.0 else x)  # finite for x = 0, whose result is _atan2_axis
    a = abs(u)
    big = a > _T3P8
    small = a <= 0.66
    base = 0.5 * PI if big else (0.0 if small else 0.25 * PI)
    extra = _MOREBITS if big else (0.0 if small else 0.5 * _MOREBITS)
    num = -1.0 if big else (a if small else a - 1.0)
    den = a if big else (1.0 if small else a + 1.0)
    r = _atan2_finish(y, x, u, base, extra, num / den)
    return _atan2_axis(y, x) if x == 0.0 else r


def fast_wrap(a):  # type: ignore[no-untyped-def]
    """``a`` wrapped to (-pi, pi]: ``pi - mod(pi - a, 2 pi)`` without ``fmod``."""
    u = PI - a
    m = u - TWO_PI * math.floor(u / TWO_PI)
    if m < 0.0:
        m += TWO_PI
    elif m >= TWO_PI:
        m -= TWO_PI
    return PI - m


def fast_sin(x):  # type: ignore[no-untyped-def]
    """``sin x`` to 1 ulp (the first half of :func:`fast_sincos`)."""
    return fast_sincos(x)[0]


def fast_cos(x):  # type: ignore[no-untyped-def]
    """``cos x`` to 1 ulp (the second half of :func:`fast_sincos`)."""
    return fast_sincos(x)[1]


def sqrt_hypot(x, y):  # type: ignore[no-untyped-def]
    """``sqrt(x*x + y*y)``: a hypot that vectorizes (within an ulp of ``math.hypot``)."""
    return math.sqrt(x * x + y * y)


def scalar_sign(x):  # type: ignore[no-untyped-def]
    """``numpy.sign`` of a finite float, without a branch LLVM cannot turn into a select."""
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


def scalar_clip(x, lo, hi):  # type: ignore[no-untyped-def]
    """``numpy.clip`` of a float."""
    return min(max(x, lo), hi)


def scalar_select(cond, a, b):  # type: ignore[no-untyped-def]
    """``numpy.where`` of a bool: both values are evaluated, as numpy does."""
    return a if cond else b


def finite(x):  # type: ignore[no-untyped-def]
    """``math.isfinite`` as one comparison (NaN compares false), which vectorizes."""
    return abs(x) < math.inf
