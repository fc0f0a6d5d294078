"""Provenance: what made an output. One record, written into every output ringnav makes.

:func:`provenance` returns::

    {"ringnav": "0.1.0",                # the package version
     "git": "4b18e63-dirty",            # `git describe --always --dirty` of a checkout, else None
     "python": "3.11.9",
     "numpy": "2.1.3",
     "scenario_sha256": "9f2c..."}      # the scenario hash (when the output has one scenario)

``git`` is set only when ringnav is imported from a git checkout (its
``__init__.py`` is tracked by git) and ``git`` can be run; an installed wheel,
a checkout without git on the path or any git error gives ``None``, never an
error.

The scenario hash is the SHA-256 (hex) of the canonical JSON of the resolved
scenario: its flat values (``section.key -> value``, every key, defaults and
descriptive keys included; exactly what ``scenario.json`` holds besides its
``provenance``), encoded by :func:`ringnav.core.jsonio.canonical` (sorted keys, no
spaces, ASCII, non-finite numbers as ``null``). Two runs with the same hash ran
the same scenario; it can be recomputed from a ``scenario.json``::

    import hashlib, json
    from ringnav.core.jsonio import canonical
    values = json.load(open("scenario.json")); values.pop("provenance")
    hashlib.sha256(canonical(values).encode()).hexdigest()

Writers: ``scenario.json``, ``metrics.json`` and ``summary.json`` carry the
record under the key ``provenance``; ``report.md`` has a provenance section;
Parquet files carry it as JSON in the schema metadata key ``ringnav.core.provenance``;
netCDF files as global attributes (:func:`netcdf_attributes`); ROS 2 bags in the
metadata's ``custom_data`` key ``ringnav.core.provenance``; a sweep's ``spec.json``.
"""

from __future__ import annotations

import functools
import hashlib
import platform
import subprocess
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ringnav import __version__
from ringnav.core.jsonio import canonical

#: Seconds allowed for ``git describe`` before it counts as unavailable.
GIT_TIMEOUT = 5.0


def scenario_hash(values: Mapping[str, Any]) -> str:
    """SHA-256 (hex) of the canonical JSON of a resolved scenario's flat values.

    A value JSON cannot hold (none in a loaded scenario) is hashed as its ``repr``.
    """
    return hashlib.sha256(canonical(dict(values), default=repr).encode("ascii")).hexdigest()


@functools.cache
def git_describe() -> str | None:
    """``git describe --always --dirty`` of the checkout ringnav runs from, or None.

    None when ringnav is not imported from a git work tree (an installed wheel,
    even inside a checkout's virtual environment), when ``git`` is missing, or
    on any git error or timeout. Run once per process.
    """
    here = Path(__file__).resolve().parent

    def git(*args: str) -> str | None:
        try:
            proc = subprocess.run(
                ["git", *args],
                cwd=here,
                capture_output=True,
                text=True,
                timeout=GIT_TIMEOUT,
                check=False,
            )
        except (OSError, subprocess.SubprocessError):
            return None
        return proc.stdout.strip() if proc.returncode == 0 else None

    if git("ls-files", "--error-unmatch", "__init__.py") is None:
        return None
    return git("describe", "--always", "--dirty") or None


def versions() -> dict[str, Any]:
    """The ringnav version, git revision, Python and numpy versions."""
    return {
        "ringnav": __version__,
        "git": git_describe(),
        "python": platform.python_version(),
        "numpy": np.__version__,
    }


def provenance(scenario: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The provenance record; with ``scenario`` (flat resolved values) its hash too."""
    record = versions()
    if scenario is not None:
        record["scenario_sha256"] = scenario_hash(scenario)
    return record


def provenance_of_many(scenarios: Mapping[str, Mapping[str, Any]]) -> dict[str, Any]:
    """The record of an output of several scenarios: their hashes by name."""
    record = versions()
    record["scenario_sha256"] = {name: scenario_hash(v) for name, v in scenarios.items()}
    return record


def netcdf_attributes(record: Mapping[str, Any]) -> dict[str, str]:
    """The record as netCDF global attributes (``ringnav_version``, ...; None left out)."""
    names = {
        "ringnav": "ringnav_version",
        "git": "ringnav_git",
        "python": "python_version",
        "numpy": "numpy_version",
        "scenario_sha256": "scenario_sha256",
    }
    attrs = {names[k]: str(v) for k, v in record.items() if k in names and v is not None}
    attrs["source"] = f"ringnav {record['ringnav']}"
    return attrs


def markdown(record: Mapping[str, Any]) -> list[str]:
    """The record as lines of a markdown section (versions; per-scenario hashes as a table)."""
    git = record.get("git")
    lines = [
        "## Provenance",
        "",
        f"ringnav {record['ringnav']}"
        + (f" (git `{git}`)" if git else "")
        + f", Python {record['python']}, numpy {record['numpy']}.",
        "",
    ]
    hashes = record.get("scenario_sha256")
    if hashes:
        lines += [
            "The scenario hash is the SHA-256 of the canonical JSON of the resolved scenario",
            "(every key of `scenario.json` but `provenance`; see docs/OUTPUTS.md).",
            "",
        ]
    if isinstance(hashes, Mapping):
        lines += ["| scenario | scenario_sha256 |", "|---|---|"]
        lines += [f"| {name} | `{h}` |" for name, h in hashes.items()]
        lines.append("")
    elif hashes:
        lines += [f"Scenario hash (SHA-256): `{hashes}`.", ""]
    return lines
