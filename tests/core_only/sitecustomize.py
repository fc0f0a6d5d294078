"""Hide ringnav's optional extras from this interpreter, as if they were not installed.

Put this folder first on ``PYTHONPATH`` and name the extras to hide in
``RINGNAV_HIDE_EXTRAS`` (comma-separated: ``physics``, ``fast``, ``sweep``,
``ros``, ``ros2``, ``live``, ``explore``, ``browser``, ``envs``, or ``all``). Python
imports this file at start-up (it is a ``sitecustomize``), before any test,
plugin or ringnav module, and sets each hidden top-level module to ``None`` in
:data:`sys.modules`: ``import mujoco`` then raises :class:`ImportError` and
``importlib.util.find_spec("mujoco")`` returns ``None``, exactly as in an
environment without the extra. Child processes inherit both variables, so a
test that starts ``python -m ringnav`` sees the same environment. ``make test-
core`` runs the suite this way (``tests/test_extras_hidden.py`` checks that
the hiding works).
"""

from __future__ import annotations

import os
import sys

#: Top-level modules of each extra of pyproject.toml (``tests/test_packaging.py``
#: checks this against the project's optional dependencies).
EXTRA_MODULES: dict[str, tuple[str, ...]] = {
    "physics": ("mujoco",),
    "fast": ("numba",),
    "sweep": ("numba", "dask", "distributed", "pyarrow", "pandas", "xarray", "h5netcdf", "h5py"),
    "ros": ("rosbags", "mcap", "mcap_ros2"),
    "ros2": ("zenoh", "rosbags"),
    "live": ("foxglove", "rosbags", "cryptography"),
    "explore": ("bokeh", "numba"),
    "browser": ("playwright",),
    "envs": ("gymnasium", "numba", "pettingzoo"),
    "learn": ("gymnasium", "numba", "pettingzoo", "stable_baselines3", "torch"),
}


def hidden_modules(value: str) -> tuple[str, ...]:
    """The modules to hide for a ``RINGNAV_HIDE_EXTRAS`` value."""
    names = [n.strip() for n in value.split(",") if n.strip()]
    extras = list(EXTRA_MODULES) if names == ["all"] else names
    unknown = [n for n in extras if n not in EXTRA_MODULES]
    if unknown:
        allowed = ", ".join(EXTRA_MODULES)
        raise SystemExit(
            f"RINGNAV_HIDE_EXTRAS: unknown extra {unknown[0]!r}; one of {allowed}, all"
        )
    return tuple(dict.fromkeys(m for extra in extras for m in EXTRA_MODULES[extra]))


for _module in hidden_modules(os.environ.get("RINGNAV_HIDE_EXTRAS", "")):
    sys.modules[_module] = None  # type: ignore[assignment]
