"""The compiled batch kernel: :mod:`ringnav.batch.scalar` compiled by numba.

Imported only when the compiled path is asked for (``pip install ringnav[fast]``).
Members run in parallel (``prange``), each with its whole time loop inside, its
state in registers and its metrics streamed; ``fastmath`` stays off so the
numbers are those of the numpy kernel and of the single-run engine.
"""

from __future__ import annotations

import hashlib
import types
from pathlib import Path
from typing import Any

import numba

from ringnav.batch import block, scalar

_MAX_THREADS: int = int(getattr(numba.config, "NUMBA_NUM_THREADS"))  # noqa: B009

_JIT = {"cache": True, "error_model": "numpy", "nogil": True}


def _compiled_copy(fn: Any, **globals_: Any) -> Any:
    """``fn`` with some globals replaced (by compiled helpers), for numba to compile.

    The copy keeps ``fn``'s code object, so numba caches it next to
    :mod:`ringnav.batch.scalar` and recompiles when that file changes; the
    interpreted functions of that module are left untouched.
    """
    g = dict(fn.__globals__)
    g.update(globals_)
    copy = types.FunctionType(fn.__code__, g, fn.__name__, fn.__defaults__, fn.__closure__)
    copy.__qualname__ = fn.__qualname__
    copy.__module__ = fn.__module__
    return copy


def _guard_kernel_cache() -> None:
    """Drop numba's cache of the kernels when any code they inline changed.

    numba checks only the timestamp of the file that defines a function, but the
    kernels inline code and constants from :mod:`ringnav.batch.scalar`,
    :mod:`ringnav.batch.layout` and :mod:`ringnav.batch.block`; a stamp of
    their contents decides instead.
    """
    here = Path(block.__file__).parent
    digest = hashlib.sha256()
    for name in ("scalar.py", "layout.py", "block.py"):
        digest.update((here / name).read_bytes())
    cache = here / "__pycache__"
    stamp = cache / "ringnav-kernels.stamp"
    try:
        if stamp.exists() and stamp.read_text() == digest.hexdigest():
            return
        for pattern in ("block.*.nb[ic]", "scalar.*.nb[ic]"):
            for f in cache.glob(pattern):
                f.unlink()
        cache.mkdir(exist_ok=True)
        stamp.write_text(digest.hexdigest())
    except OSError:  # read-only install: numba then does not cache either
        return


_guard_kernel_cache()
_helpers = {
    name: numba.njit(inline="always", **_JIT)(getattr(scalar, name))  # type: ignore[call-overload]
    for name in ("fast_sincos", "fast_atan2", "fast_wrap")
}
_member = numba.njit(**_JIT)(_compiled_copy(scalar.run_member, **_helpers))  # type: ignore[call-overload]
_members: Any = numba.njit(parallel=True, **_JIT)(  # type: ignore[call-overload]
    _compiled_copy(scalar.run_members_parallel, member=_member, prange=numba.prange)
)
_members_serial: Any = numba.njit(**_JIT)(  # type: ignore[call-overload]
    _compiled_copy(scalar.run_members, member=_member)
)


_block = numba.njit(**_JIT)(_compiled_copy(block.run_block, **_helpers))  # type: ignore[call-overload]
_blocks: Any = numba.njit(parallel=True, **_JIT)(  # type: ignore[call-overload]
    _compiled_copy(block.run_blocks, block=_block, prange=numba.prange)
)
_blocks_serial: Any = numba.njit(**_JIT)(_compiled_copy(block.run_blocks_serial, block=_block))  # type: ignore[call-overload]


def run_compiled(*args: Any, threads: int | None = None, kernel: str = "block") -> None:
    """Run the kernel with the arguments of :func:`ringnav.batch.scalar.run_members`.

    ``kernel="block"`` (default) runs members of the same kinds in SIMD blocks
    (:mod:`ringnav.batch.block`); ``"member"`` runs each member's own time loop
    (:func:`ringnav.batch.scalar.run_member`, the straightforward compiled loop).
    ``threads=1`` runs on the calling thread (no thread pool: safe inside Dask
    workers and other threaded hosts); otherwise ``threads`` (default: all) cores.
    """
    if threads is not None and threads != 1:
        set_threads(threads)
    if kernel == "member":
        (_members_serial if threads == 1 else _members)(*args)
        return
    P, Q0, S0, table, tstart, tlen, valid, n, dt, sub, radius, M, F = args
    blocks, counts = block.block_plan(P, valid)
    run = _blocks_serial if threads == 1 else _blocks
    run(P, Q0, S0, table, tstart, tlen, blocks, counts, n, dt, sub, radius, M, F)


def set_threads(n: int | None) -> int:
    """Use ``n`` threads (None: all cores); return the number in use."""
    if n is not None:
        numba.set_num_threads(max(1, min(int(n), _MAX_THREADS)))
    return int(numba.get_num_threads())


def available_threads() -> int:
    """Most threads numba may use."""
    return int(_MAX_THREADS)


__all__ = ["available_threads", "run_compiled", "set_threads"]
