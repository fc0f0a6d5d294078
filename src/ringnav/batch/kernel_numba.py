"""The compiled batch kernel: :mod:`ringnav.batch.scalar` compiled by numba.

Imported only when the compiled path is asked for (``pip install ringnav[fast]``).
Members run in parallel (``prange``), each with its whole time loop inside, its
state in registers and its metrics streamed; ``fastmath`` stays off so the
numbers are those of the numpy kernel and of the single-run engine.
"""

from __future__ import annotations

from typing import Any

import numba

from ringnav.batch import scalar

_MAX_THREADS: int = int(getattr(numba.config, "NUMBA_NUM_THREADS"))  # noqa: B009

scalar.member = numba.njit(cache=True, error_model="numpy", nogil=True)(scalar.run_member)
scalar.prange = numba.prange
_members: Any = numba.njit(cache=True, error_model="numpy", nogil=True, parallel=True)(
    scalar.run_members_parallel
)
_members_serial: Any = numba.njit(cache=True, error_model="numpy", nogil=True)(scalar.run_members)


def run_compiled(*args: Any, threads: int | None = None) -> None:
    """Run the kernel with the arguments of :func:`ringnav.batch.scalar.run_members`.

    ``threads=1`` runs the serial kernel on the calling thread (no thread pool:
    safe inside Dask workers and other threaded hosts); otherwise the parallel
    kernel uses ``threads`` (default: all) cores.
    """
    if threads == 1:
        _members_serial(*args)
        return
    if threads is not None:
        set_threads(threads)
    _members(*args)


def set_threads(n: int | None) -> int:
    """Use ``n`` threads (None: all cores); return the number in use."""
    if n is not None:
        numba.set_num_threads(max(1, min(int(n), _MAX_THREADS)))
    return int(numba.get_num_threads())


def available_threads() -> int:
    """Most threads numba may use."""
    return int(_MAX_THREADS)


__all__ = ["available_threads", "run_compiled", "set_threads"]
