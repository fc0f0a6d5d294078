"""Shared by the study tests: each table has its units sidecar, the folder its record."""

from __future__ import annotations

import csv
import json
import re
from collections.abc import Callable, Sequence
from pathlib import Path

import pytest

from ringnav.core.units import UNITS

TableCheck = Callable[[Path, str, Sequence[str]], dict[str, object]]


def check_tables(out: Path, study: str, tables: Sequence[str]) -> dict[str, object]:
    """Assert each CSV of ``tables`` has ``<stem>.units.json`` naming every column's unit,
    in order, as :data:`ringnav.core.units.UNITS` gives it, and that ``out/study.json`` names the
    study and the tables and holds the provenance record; return that record."""
    for name in tables:
        with (out / name).open(encoding="utf-8") as fh:
            header = next(csv.reader(fh))
        units = json.loads((out / name).with_name(f"{Path(name).stem}.units.json").read_text())
        assert list(units) == header, name
        assert units == {column: UNITS[column] for column in header}, name
    record = json.loads((out / "study.json").read_text("utf-8"))
    assert record["study"] == study
    assert record["tables"] == {n: f"{Path(n).stem}.units.json" for n in tables}
    prov = record["provenance"]
    assert {"ringnav", "git", "python", "numpy", "scenario_sha256"} <= set(prov)
    hashes = prov["scenario_sha256"]
    assert hashes
    assert all(re.fullmatch(r"[0-9a-f]{64}", h) for h in hashes.values())
    return record


@pytest.fixture
def tables_described() -> TableCheck:
    """:func:`check_tables`."""
    return check_tables
