"""What ships: the sdist's MANIFEST.in holds what the tests need, and the extras hider of
``make test-core`` knows every optional dependency of pyproject.toml."""

from __future__ import annotations

import importlib.util
import re
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _hider_modules() -> dict[str, tuple[str, ...]]:
    """``EXTRA_MODULES`` of tests/core_only/sitecustomize.py, loaded under its own name."""
    path = Path(__file__).parent / "core_only" / "sitecustomize.py"
    spec = importlib.util.spec_from_file_location("ringnav_tests_hider", path)
    assert spec is not None
    assert spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return dict(module.EXTRA_MODULES)


def _pyproject() -> dict[str, object]:
    return tomllib.loads((ROOT / "pyproject.toml").read_text("utf-8"))


#: Distributions whose top-level module has another name.
MODULE_OF = {"eclipse_zenoh": "zenoh", "mcap_ros2_support": "mcap_ros2", "foxglove_sdk": "foxglove"}


def _modules(requirement: str) -> set[str]:
    """Top-level modules of a requirement: ``dask[distributed]>=1`` -> dask, distributed."""
    m = re.match(r"([A-Za-z0-9_.-]+)(?:\[([^\]]+)\])?", requirement)
    assert m is not None, requirement
    extras = {e.strip() for e in m.group(2).split(",")} if m.group(2) else set()
    name = m.group(1).replace("-", "_").lower()
    return {MODULE_OF.get(name, name), *extras}


def test_the_hider_knows_every_optional_dependency() -> None:
    optional = _pyproject()["project"]["optional-dependencies"]  # type: ignore[index]
    declared = {
        extra: set().union(*(_modules(r) for r in reqs))
        for extra, reqs in optional.items()
        if extra != "dev"
    }
    assert {extra: set(mods) for extra, mods in _hider_modules().items()} == declared


def test_the_sdist_holds_the_tests_the_docs_they_read_and_the_benchmarks(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    egg_info = pytest.importorskip("setuptools.command.egg_info")
    monkeypatch.chdir(ROOT)
    files = egg_info.FileList()
    files.findall(".")
    for line in (ROOT / "MANIFEST.in").read_text("utf-8").splitlines():
        if line.strip() and not line.startswith("#"):
            files.process_template_line(line)
    shipped = set(files.files)
    needed = {
        p.relative_to(ROOT).as_posix()
        for folder in ("tests", "benchmarks")
        for p in (ROOT / folder).rglob("*")
        if p.is_file() and "__pycache__" not in p.parts and p.suffix != ".pyc"
    }
    needed |= {"Makefile", ".ci/run"}
    # every docs/NAME.md a test opens
    for test in (ROOT / "tests").rglob("*.py"):
        needed |= {f"docs/{n}" for n in re.findall(r'"docs" / "([\w.-]+)"', test.read_text())}
    assert needed - shipped == set()
    assert "docs/ENGINES.md" in shipped
    assert not any("__pycache__" in f or f.endswith(".pyc") for f in shipped)
