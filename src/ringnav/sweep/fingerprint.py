"""A sweep's fingerprint: the spec, the base files, the resolved base and the version.

``spec.json`` stores this fingerprint; a rerun into the folder whose fingerprint
differs is refused, so chunks computed from an edited base file (or by another
ringnav version) never mix with new ones.
"""

from __future__ import annotations

import hashlib
import json
import tomllib
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import Any

from ringnav import __version__
from ringnav.scenarios.loader import Scenario, bundled_names

_DATA = "ringnav.scenarios.data"
_MAX_DEPTH = 64


def base_files(name_or_path: str) -> list[tuple[str, str]]:
    """``(source, text)`` of a scenario file and of every file it inherits from.

    Follows ``scenario.base`` the way :func:`ringnav.scenarios.loader.load_scenario`
    does (a bundled name first, else a path, relative to the file naming it).
    The scenario has been loaded already, so every file exists and parses.
    """
    chain: list[tuple[str, str]] = []
    name, here = name_or_path, None
    seen: set[str] = set()
    while name and name not in seen and len(chain) < _MAX_DEPTH:
        seen.add(name)
        if name in bundled_names():
            text = resources.files(_DATA).joinpath(f"{name}.toml").read_text("utf-8")
            source, here = f"bundled:{name}", None
        else:
            path = Path(name)
            if here is not None and not path.is_absolute():
                path = here / path
            text = path.read_text("utf-8")
            source, here = str(path), path.parent
        chain.append((source, text))
        section = tomllib.loads(text).get("scenario", {})
        base = section.get("base", "") if isinstance(section, Mapping) else ""
        name = base if isinstance(base, str) else ""
    return chain


def fingerprint(spec: Mapping[str, Any], base_name: str, base: Scenario) -> str:
    """A 16-hex-digit hash of the spec (``SweepSpec.to_json()``), the text of every
    base file, the resolved base scenario's values and the package version."""
    doc = {
        "spec": dict(spec),
        "base_files": [text for _, text in base_files(base_name)],
        "base_values": dict(base.values),
        "version": __version__,
    }
    text = json.dumps(doc, sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()[:16]
