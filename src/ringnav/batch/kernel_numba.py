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

from ringnav.batch import block, closed_loop, scalar
from ringnav.batch import layout as L
from ringnav.controllers import law
from ringnav.core import elementary, fastmath
from ringnav.core.elementary import SCALAR
from ringnav.core.errors import ConfigError
from ringnav.references import registry

_MAX_THREADS: int = int(getattr(numba.config, "NUMBA_NUM_THREADS"))  # noqa: B009

_JIT = {"cache": True, "error_model": "numpy", "nogil": True}


def _inline(fn: Any) -> Any:
    return numba.njit(inline="always", **_JIT)(fn)  # type: ignore[call-overload]


def _scalar_env() -> dict[Any, Any]:
    """:data:`ringnav.core.elementary.SCALAR`, each Python function compiled for inlining."""
    env: dict[Any, Any] = {}
    for default, scalar_fn in SCALAR.items():
        if isinstance(scalar_fn, types.FunctionType):
            env[default] = _inline(elementary.rebind(scalar_fn, {}, jit=_inline))
        else:  # a builtin numba compiles itself (max, math.hypot, math.isfinite, ...)
            env[default] = scalar_fn
    return env


#: Every source file the compiled kernels inline (filled while they are built).
_SOURCES: set[str] = set()


def _with_kinds(env: dict[Any, Any]) -> dict[Any, Any]:
    """``env`` with the registered kinds' dispatch (:func:`.closed_loop.kind_env`): the
    chains ``if code == k: return f_k(...)`` of the kinds registered now, compiled."""
    jit = _inline
    kinds = closed_loop.kind_env(env, jit=lambda fn: jit(_track(fn)))
    return {**env, **kinds}


def _track(fn: Any) -> Any:
    """``fn``, its source file noted in :data:`_SOURCES` (the cache's stamp)."""
    _SOURCES.add(fn.__code__.co_filename)
    return fn


#: The member kernel's binding: the scalar functions of ``SCALAR``.
_SCALAR_ENV = _scalar_env()
_MEMBER_ENV = _with_kinds(_SCALAR_ENV)
#: The block kernel's: the same, with the comparisons, square roots and atan2 (one
#: division for its three branches) that vectorize best; each equal to the member's.
_BLOCK_ENV = _with_kinds(
    {
        **_SCALAR_ENV,
        elementary.hypot: _inline(fastmath.sqrt_hypot),
        elementary.isfinite: _inline(fastmath.finite),
        elementary.atan2: _inline(elementary.rebind(fastmath.lanes_atan2, {}, jit=_inline)),
    }
)
#: The reference codes compiled in: the VdP reference's and the kinds registered when
#: this module was imported (a kind registered later is refused by :func:`run_compiled`).
COMPILED_REF_CODES = frozenset(L.KERNEL_CODES)


def _compile(fn: Any, env: dict[Any, Any], **names: Any) -> Any:
    """``fn`` rebound to ``env`` (with the model functions it calls), for numba."""
    return elementary.rebind(fn, env, jit=_inline, names=names, files=_SOURCES)


def _guard_kernel_cache(
    files: set[str],
    here: Path | None = None,
    patterns: tuple[str, ...] = ("block.*.nb[ic]", "scalar.*.nb[ic]"),
) -> None:
    """Drop numba's cache of the kernels when any code they inline changed.

    numba checks only the timestamp of the file that defines a function, but the
    kernels inline code and constants from the model modules (references,
    controllers, plants, sim.rk4, metrics_stream, elementary, fastmath) and the
    codes of :mod:`ringnav.batch.layout` (some from the reference registry and
    the sign modes of the law); a stamp of the contents of every such file decides.
    ``here`` is the package whose ``__pycache__`` holds the kernels' cache files
    (``patterns``); default this one (the fleet kernel passes its own).
    """
    layout_dir = Path(block.__file__).parent
    here = layout_dir if here is None else here
    digest = hashlib.sha256()
    constants = {str(layout_dir / "layout.py"), registry.__file__, law.__file__}
    constants |= {elementary.__file__, fastmath.__file__}  # bound, not rebound: not in files
    for name in sorted(files | constants):
        digest.update(Path(name).read_bytes())
    cache = here / "__pycache__"
    stamp = cache / "ringnav-kernels.stamp"
    try:
        if stamp.exists() and stamp.read_text() == digest.hexdigest():
            return
        for pattern in patterns:
            for f in cache.glob(pattern):
                f.unlink()
        cache.mkdir(exist_ok=True)
        stamp.write_text(digest.hexdigest())
    except OSError:  # read-only install: numba then does not cache either
        return


_member = numba.njit(**_JIT)(_compile(scalar.run_member, _MEMBER_ENV))  # type: ignore[call-overload]
_members: Any = numba.njit(parallel=True, **_JIT)(  # type: ignore[call-overload]
    _compile(scalar.run_members_parallel, _MEMBER_ENV, member=_member, prange=numba.prange)
)
_members_serial: Any = numba.njit(**_JIT)(  # type: ignore[call-overload]
    _compile(scalar.run_members, _MEMBER_ENV, member=_member)
)


_block = numba.njit(**_JIT)(_compile(block.run_block, _BLOCK_ENV))  # type: ignore[call-overload]
_blocks: Any = numba.njit(parallel=True, **_JIT)(  # type: ignore[call-overload]
    _compile(block.run_blocks, _BLOCK_ENV, block=_block, prange=numba.prange)
)
_blocks_serial: Any = numba.njit(**_JIT)(  # type: ignore[call-overload]
    _compile(block.run_blocks_serial, _BLOCK_ENV, block=_block)
)
#: The single run with its time series (:func:`ringnav.batch.scalar.run_record`).
record: Any = numba.njit(**_JIT)(_compile(scalar.run_record, _MEMBER_ENV))  # type: ignore[call-overload]
_guard_kernel_cache(_SOURCES)


def run_compiled(*args: Any, threads: int | None = None, kernel: str = "block") -> None:
    """Run the kernel on ``(P, Q0, S0, table, tstart, tlen, valid, n, dt, sub, radius, M,
    F)`` (packed by :func:`ringnav.batch.scalar.kernel_args` into the arguments of
    :func:`ringnav.batch.scalar.run_members`).

    ``kernel="block"`` (default) runs members of the same kinds in SIMD blocks
    (:mod:`ringnav.batch.block`), and governed, lane-changing or observed members on the member
    kernel (:func:`ringnav.batch.block.on_members`); ``"member"`` runs each member's own time loop
    (:func:`ringnav.batch.scalar.run_member`, the straightforward compiled loop).
    ``threads=1`` runs on the calling thread (no thread pool: safe inside Dask
    workers and other threaded hosts); otherwise ``threads`` (default: all) cores.
    """
    if threads is not None and threads != 1:
        set_threads(threads)
    P, Q0, S0, tabs, valid, run, M, F = scalar.kernel_args(args)
    late = sorted({int(c) for c in P[valid, L.REF_KIND]} - COMPILED_REF_CODES)
    if late:
        raise ConfigError(
            "reference.kind",
            f"batch code(s) {late} were registered after the compiled kernel was built "
            f"(it runs {sorted(COMPILED_REF_CODES)}); register the kind before "
            "ringnav.batch.kernel_numba is imported, or use backend='numpy'",
        )
    members = _members_serial if threads == 1 else _members
    if kernel == "member":
        members(P, Q0, S0, tabs, valid, run, M, F)
        return
    special = block.on_members(P, valid)
    if special.any():
        members(P, Q0, S0, tabs, special, run, M, F)
    blocks, counts = block.block_plan(P, valid & ~special)
    (_blocks_serial if threads == 1 else _blocks)(P, Q0, S0, tabs, blocks, counts, run, M, F)


def set_threads(n: int | None) -> int:
    """Use ``n`` threads (None: all cores); return the number in use."""
    if n is not None:
        numba.set_num_threads(max(1, min(int(n), _MAX_THREADS)))
    return int(numba.get_num_threads())


def available_threads() -> int:
    """Most threads numba may use."""
    return int(_MAX_THREADS)


__all__ = ["available_threads", "run_compiled", "set_threads"]
