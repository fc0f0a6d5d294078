"""Formatting of values in the markdown tables of reports."""

from __future__ import annotations

import math
from typing import Any

import numpy as np


def cell(value: Any, digits: int = 4) -> str:
    """A table cell: ``-`` for missing, ``n/a`` for non-finite, ``digits`` significant figures.

    Booleans print as ``1`` / ``0`` (so a column of them reads as a success rate).
    """
    if value is None:
        return "-"
    if isinstance(value, bool | np.bool_):
        return "1" if value else "0"
    if isinstance(value, float | np.floating):
        v = float(value)
        return f"{v:.{digits}g}" if math.isfinite(v) else "n/a"
    return str(value)
