"""Shared check of the sweep tests: a row replays with `ringnav run` to 1e-9."""

from __future__ import annotations

import json
import math
import shlex
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import pytest

from ringnav.cli import main


def assert_rows_replay(
    spec: Path,
    out: Path,
    rows: Mapping[str, Sequence[Any]],
    indices: Iterable[int],
    capsys: pytest.CaptureFixture[str],
) -> None:
    """Each row's ``--replay`` command, run, gives the row's metrics to 1e-9."""
    for row in indices:
        capsys.readouterr()
        assert main(["sweep", str(spec), "--out", str(out), "--replay", str(row)]) == 0
        command = shlex.split(capsys.readouterr().out.strip())
        assert main([*command[1:], "--no-figures", "--quiet"]) == 0, command
        replayed = Path(command[command.index("--out") + 1]) / "metrics.json"
        metrics = json.loads(replayed.read_text())
        del metrics["units"], metrics["provenance"]  # what describes the metrics
        for key, value in metrics.items():
            got = rows[key][row]
            if isinstance(value, str):
                assert got == value, (row, key)
            elif value is None:
                assert got is None or math.isnan(got), (row, key)
            else:
                assert math.isclose(got, value, rel_tol=1e-9, abs_tol=1e-12), (row, key)
