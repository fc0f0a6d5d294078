"""The `sweep` fixture: :data:`specs.SPEC` on :data:`specs.BASE`, in a fresh folder."""

from __future__ import annotations

from pathlib import Path

import pytest
from specs import BASE, SPEC


@pytest.fixture
def sweep(tmp_path: Path) -> tuple[Path, Path]:
    (tmp_path / "base.toml").write_text(BASE)
    (tmp_path / "spec.toml").write_text(SPEC)
    return tmp_path / "spec.toml", tmp_path / "out"
