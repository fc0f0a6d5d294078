"""The compiled fleet kernel: :mod:`ringnav.fleet.kernel` compiled by numba.

Imported only when the compiled path is asked for (``pip install ringnav[fast]``).
Episodes run in parallel (``prange``), each with its whole time loop and its
robots inside it. The binding is the batch member kernel's
(:mod:`ringnav.batch.kernel_numba`): the same scalar elementary functions,
``fastmath`` off, every model formula inlined from its one source.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numba

from ringnav import elementary
from ringnav.batch import kernel_numba as batch_numba
from ringnav.fleet import kernel

_SOURCES: set[str] = set()


def _compile(fn: Any, **names: Any) -> Any:
    return elementary.rebind(
        fn, batch_numba._MEMBER_ENV, jit=batch_numba._inline, names=names, files=_SOURCES
    )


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
