"""The environments' step compiled: :mod:`ringnav.envs.kernel` through numba.

Imported only when the compiled path is asked for (``pip install ringnav[fast]``).
The binding is the batch member kernel's (:mod:`ringnav.batch.kernel_numba`): the same
scalar elementary functions, ``fastmath`` off, so an environment's trajectory is the
one the interpreted step and the member kernel compute, bit for bit.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numba

from ringnav.batch import kernel_numba as batch_numba
from ringnav.core import elementary
from ringnav.envs import kernel

_SOURCES: set[str] = set()


def _jit(fn: Any) -> Any:
    # The state codec is generated (no source file): numba cannot cache it on its own,
    # and need not, since it is inlined into the cached steps below.
    generated = fn.__code__.co_filename.startswith("<")
    opts = {**batch_numba._JIT, "cache": not generated}
    return numba.njit(inline="always", **opts)(fn)  # type: ignore[call-overload]


def _compile(fn: Any) -> Any:
    compiled = elementary.rebind(fn, batch_numba._MEMBER_ENV, jit=_jit, files=_SOURCES)
    return numba.njit(**batch_numba._JIT)(compiled)  # type: ignore[call-overload]


#: :func:`ringnav.envs.kernel.reset_envs` and :func:`~ringnav.envs.kernel.step_envs`, compiled.
reset_envs: Any = _compile(kernel.reset_envs)
step_envs: Any = _compile(kernel.step_envs)
_SOURCES.add(__file__)
batch_numba._guard_kernel_cache(
    {f for f in _SOURCES if not f.startswith("<")},
    Path(kernel.__file__).parent,
    ("kernel.*.nb[ic]",),
)

__all__ = ["reset_envs", "step_envs"]
