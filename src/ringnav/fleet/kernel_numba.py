"""The compiled fleet kernel: :mod:`ringnav.fleet.kernel` compiled by numba.

Imported only when the compiled path is asked for (``pip install ringnav[fast]``).
Episodes run in parallel (``prange``), each with its whole time loop and its
robots inside it. The binding is the batch member kernel's
(:mod:`ringnav.batch.kernel_numba`): the same scalar elementary functions,
``fastmath`` off, every model formula inlined from its one source.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numba

from ringnav.batch import kernel_numba as batch_numba
from ringnav.core import elementary
from ringnav.fleet import kernel

_SOURCES: set[str] = set()


def _libm_sincos(x):  # type: ignore[no-untyped-def]
    """``(sin x, cos x)`` of the C library, as :func:`numpy.sin` and :func:`numpy.cos`."""
    return math.sin(x), math.cos(x)


def _numpy_wrap(a):  # type: ignore[no-untyped-def]
    """:func:`ringnav.core.angles.wrap` of a float, ``pi - mod(pi - a, 2 pi)``: Python's float ``%``
    is numpy's ``mod`` (``fmod``, then the divisor's sign), in numba as in the interpreter."""
    return math.pi - (math.pi - a) % TWO_PI


TWO_PI = 2.0 * math.pi

#: The fleet kernel's binding: the member kernel's, with the numpy fleet loop's own
#: elementary functions (the C library's sin, cos, atan2 and hypot, numpy's ``mod`` in
#: ``wrap``). The CBF filter's projection can be ill-conditioned (two nearly parallel
#: barrier lines), so that an ulp of difference in a sine grows to 1e-6 m within seconds
#: where robots crowd; with these the kernel computes the numpy loop's numbers.
_FLEET_ENV = {
    **batch_numba._MEMBER_ENV,
    elementary.sin: math.sin,
    elementary.cos: math.cos,
    elementary.sincos: batch_numba._inline(_libm_sincos),
    elementary.atan2: math.atan2,
    elementary.hypot: math.hypot,
    elementary.wrap: batch_numba._inline(_numpy_wrap),
}


def _compile(fn: Any, **names: Any) -> Any:
    return elementary.rebind(fn, _FLEET_ENV, jit=batch_numba._inline, names=names, files=_SOURCES)


_JIT = batch_numba._JIT
#: One episode, optionally with its record (:func:`ringnav.fleet.kernel.run_episode`).
record: Any = numba.njit(**_JIT)(_compile(kernel.run_episode))  # type: ignore[call-overload]
_episodes: Any = numba.njit(parallel=True, **_JIT)(  # type: ignore[call-overload]
    _compile(kernel.run_episodes, episode=record, prange=numba.prange)
)
_episodes_serial: Any = numba.njit(**_JIT)(  # type: ignore[call-overload]
    _compile(kernel.run_episodes_serial, episode=record)
)
# This file's binding (which functions are compiled how) is part of the compiled code too:
# numba's own check sees only kernel.py's timestamp.
_SOURCES.add(__file__)
batch_numba._guard_kernel_cache(_SOURCES, Path(kernel.__file__).parent, ("kernel.*.nb[ic]",))


def run_compiled(*args: Any, threads: int | None = None) -> None:
    """Run :func:`ringnav.fleet.kernel.run_episodes` compiled; ``threads=1`` on the calling
    thread (no thread pool: safe inside Dask workers), else ``threads`` (default all) cores."""
    if threads == 1:
        _episodes_serial(*args)
        return
    if threads is not None:
        batch_numba.set_threads(threads)
    _episodes(*args)


__all__ = ["record", "run_compiled"]
