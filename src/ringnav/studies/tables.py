"""Write a study's tidy table (one row per run) as CSV with exact floats."""

from __future__ import annotations

import csv
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ringnav.io.outdir import atomic_path


def write_csv(path: Path, columns: Mapping[str, Any]) -> Path:
    """Columns of equal length to ``path``; floats as ``repr`` (round-trip), NaN as empty."""
    names = list(columns)
    cols = [np.asarray(columns[n]).tolist() for n in names]
    n = len(cols[0]) if cols else 0
    with atomic_path(path) as tmp, tmp.open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(names)
        for i in range(n):
            w.writerow([_cell(c[i]) for c in cols])
    return path


def _cell(v: Any) -> str:
    if isinstance(v, float):
        return "" if math.isnan(v) else repr(v)
    return str(v)
