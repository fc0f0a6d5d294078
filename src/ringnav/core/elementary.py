"""The elementary functions the model formulas call, and how each engine rebinds them.

Every model formula (the reference flows (14)-(21), the errors (22), the law
(26)-(27) and its sign modes, Lyapunov (31), the RK4 step, the streamed
metrics) is written once, as plain arithmetic on its arguments plus the
functions below. Imported from here they are numpy's, so one formula serves a
float and, element-wise, an array of any shape: the single-run engine and the
numpy batch kernel call the formulas as they are.

The scalar kernels call copies made by :func:`rebind`, in which these names
are bound to their scalar counterparts of :data:`SCALAR` (the 1-ulp sin, cos and
atan2 of :mod:`ringnav.core.fastmath`, ``min``/``max`` for clip, a conditional
expression for select) and which numba compiles (``inline="always"``) into
the member and block kernels. The formula itself is never restated.
"""

from __future__ import annotations

import inspect
import math
import types
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from ringnav.core import fastmath
from ringnav.core.angles import wrap

__all__ = [
    "SCALAR",
    "atan2",
    "clip",
    "cos",
    "floor",
    "hypot",
    "isfinite",
    "maximum",
    "minimum",
    "rebind",
    "select",
    "sign",
    "sin",
    "sincos",
    "wrap",
]

sin = np.sin
cos = np.cos
atan2 = np.arctan2
hypot = np.hypot
sign = np.sign
clip = np.clip
select = np.where
maximum = np.maximum
minimum = np.minimum
isfinite = np.isfinite
floor = np.floor


def sincos(x: Any) -> tuple[Any, Any]:
    """``(sin x, cos x)``; the compiled kernels share one argument reduction."""
    return np.sin(x), np.cos(x)


#: The scalar binding of every function above (interpreted or compiled by numba).
SCALAR: Mapping[Any, Any] = {
    sin: fastmath.fast_sin,
    cos: fastmath.fast_cos,
    sincos: fastmath.fast_sincos,
    atan2: fastmath.fast_atan2,
    hypot: math.hypot,
    wrap: fastmath.fast_wrap,
    sign: fastmath.scalar_sign,
    clip: fastmath.scalar_clip,
    select: fastmath.scalar_select,
    maximum: max,
    minimum: min,
    isfinite: math.isfinite,
    floor: math.floor,
}


def _lookup(env: Mapping[Any, Any], value: Any) -> Any:
    try:
        return env.get(value, None)
    except TypeError:  # unhashable module-level value (an array): never rebound
        return None


def _global_names(code: types.CodeType) -> list[str]:
    """Names ``code`` and the code nested in it (comprehensions, lambdas) may look up."""
    names = list(code.co_names)
    for const in code.co_consts:
        if isinstance(const, types.CodeType):
            names.extend(_global_names(const))
    return names


def rebind(
    fn: Callable[..., Any],
    env: Mapping[Any, Any],
    *,
    jit: Callable[[Callable[..., Any]], Any] | None = None,
    names: Mapping[str, Any] | None = None,
    files: set[str] | None = None,
    _memo: dict[Any, Any] | None = None,
) -> Any:
    """A copy of ``fn`` in which each global ``f`` that is a key of ``env`` is ``env[f]``.

    The ringnav functions that ``fn`` calls are rebound the same way, recursively
    (each copy passed through ``jit``, e.g. ``numba.njit(inline="always")``), so a
    kernel and every model formula it calls see one binding. ``names`` replaces
    globals of ``fn`` itself by name (e.g. ``prange``). The source files of every
    function copied are added to ``files`` (numba's cache must be dropped when
    any of them changes). The copies keep their code objects; ``fn`` is untouched.
    """
    memo: dict[Any, Any] = {} if _memo is None else _memo
    g = dict(fn.__globals__)
    for name in _global_names(fn.__code__):
        if name not in g:
            continue
        value = g[name]
        if names is not None and name in names:
            g[name] = names[name]
            continue
        bound = _lookup(env, value)
        if bound is not None:
            g[name] = bound
        elif (
            inspect.isfunction(value)
            and value.__module__.startswith("ringnav.")
            and value is not fn
        ):
            if value not in memo:
                inner = rebind(value, env, jit=jit, files=files, _memo=memo)
                memo[value] = inner if jit is None else jit(inner)
            g[name] = memo[value]
    if files is not None:
        files.add(fn.__code__.co_filename)
    copy = types.FunctionType(fn.__code__, g, fn.__name__, fn.__defaults__, fn.__closure__)
    copy.__qualname__ = fn.__qualname__
    copy.__module__ = fn.__module__
    copy.__doc__ = fn.__doc__
    return copy
