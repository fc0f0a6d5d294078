"""Write a study's tidy tables (one row per run) and its record of what made them.

Each table is a CSV with exact floats and a units sidecar beside it
(``entry_map.csv`` -> ``entry_map.units.json``, ``{column: unit}`` from
:mod:`ringnav.core.units`, as ``ringnav run`` writes ``timeseries.units.json``);
``study.json`` in the study's folder names the study, its options and tables,
and holds the provenance record (:mod:`ringnav.core.provenance`) with the hash of
each scenario the study ran from.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ringnav.core.jsonio import dumps
from ringnav.core.provenance import provenance_of_many
from ringnav.core.units import units_of
from ringnav.io.outdir import atomic_path, write_text_atomic
from ringnav.io.timeseries import units_path, write_units

if TYPE_CHECKING:  # pragma: no cover
    from ringnav.batch.engine import Backend
    from ringnav.core.progress import Progress

#: The record of a study's folder: the study, its options, its tables and the provenance.
RECORD = "study.json"


@dataclass(frozen=True, slots=True, kw_only=True)
class StudyRun:
    """How ``ringnav study NAME`` runs one of the studies that take no options of their own.

    Attributes
    ----------
    out : Path
        The study's folder (created when its tables are written).
    quick : bool
        A coarse, short version (a smoke test).
    backend : str
        The batch engine's backend (:data:`ringnav.batch.engine.Backend`).
    log : callable
        Where the study's lines of progress and findings go.
    progress : callable, optional
        ``progress(done, total)`` in runs.
    """

    out: Path
    quick: bool = False
    backend: Backend = "auto"
    log: Callable[[str], None] = print
    progress: Progress | None = None


def write_study(
    out: Path,
    study: str,
    tables: Mapping[str, Mapping[str, Any]],
    *,
    scenarios: Mapping[str, Mapping[str, Any]],
    options: Mapping[str, Any],
) -> list[Path]:
    """Write each of ``tables`` (file name -> columns, :func:`write_csv`) into ``out``, then
    its :func:`write_record`; returns every table, its units sidecar and the record."""
    Path(out).mkdir(parents=True, exist_ok=True)
    written = [p for name, columns in tables.items() for p in write_csv(out / name, columns)]
    record = write_record(out, study, scenarios=scenarios, tables=written[::2], options=options)
    return [*written, record]


def write_csv(path: Path, columns: Mapping[str, Any]) -> list[Path]:
    """Columns of equal length to ``path`` and their units sidecar; returns both paths.

    Floats as ``repr`` (round-trip), NaN as an empty cell, booleans as 1 and 0.
    Every column must have a unit (:func:`~ringnav.core.units.units_of`) before anything
    is written.
    """
    names = list(columns)
    units_of(names)
    cols = [np.asarray(columns[n]).tolist() for n in names]
    n = len(cols[0]) if cols else 0
    with atomic_path(path) as tmp, tmp.open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(names)
        for i in range(n):
            w.writerow([_cell(c[i]) for c in cols])
    write_units(units_path(path), names)
    return [Path(path), units_path(path)]


def write_record(
    out: Path,
    study: str,
    *,
    scenarios: Mapping[str, Mapping[str, Any]],
    tables: Sequence[Path],
    options: Mapping[str, Any],
) -> Path:
    """``out/study.json``: the study, ``options``, the ``tables`` and the provenance record.

    ``scenarios`` maps a name to the flat values of each scenario the study ran
    from (its base with the study's overrides); the record holds their hashes by name.
    """
    record = {
        "study": study,
        "options": dict(options),
        "tables": {Path(t).name: units_path(t).name for t in tables},
        "provenance": provenance_of_many(scenarios),
    }
    path = Path(out) / RECORD
    write_text_atomic(path, dumps(record))
    return path


def _cell(v: Any) -> str:
    if isinstance(v, bool):
        return str(int(v))
    if isinstance(v, float):
        return "" if math.isnan(v) else repr(v)
    return str(v)
