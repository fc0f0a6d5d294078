"""The reproduction's numbers do not move: every paper scenario's metrics.json against a
stored copy (tests/data/reproduce-metrics.json, written by `ringnav reproduce`; the other
single-robot bundled scenarios in tests/data/bundled-metrics.json), to 1e-12
(relative, or absolute for the errors that end near zero: a final |e2| of 4e-9 m moves by
1e-16 m when an engine's elementary functions differ by an ulp).

A refactor of the model, an engine or a kernel must leave these unchanged; a deliberate
change of a number regenerates the copy and says why in docs/REPRODUCTION.md.
"""

from __future__ import annotations

import importlib.util
import json
import math
from pathlib import Path
from typing import Any

import pytest

from ringnav.drivers.runner import run
from ringnav.metrics import jsonable
from ringnav.reports.reproduce import paper_scenarios
from ringnav.scenarios.loader import bundled_names, load_scenario

DATA = Path(__file__).parent / "data"
PAPER: dict[str, dict[str, Any]] = json.loads((DATA / "reproduce-metrics.json").read_text("utf-8"))
#: The bundled single-robot scenarios that are no figure of the paper (the fleets have
#: their own copy: tests/fleet/test_fleet_numbers.py).
OTHERS: dict[str, dict[str, Any]] = json.loads((DATA / "bundled-metrics.json").read_text("utf-8"))
STORED = {**PAPER, **OTHERS}
RTOL = ATOL = 1e-12


def test_the_stored_copy_covers_every_paper_scenario() -> None:
    assert sorted(PAPER) == sorted(paper_scenarios())


def test_the_stored_copies_cover_every_single_robot_scenario() -> None:
    single = [n for n in bundled_names() if load_scenario(n).config.scenario.kind != "fleet"]
    assert sorted(STORED) == sorted(single)


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(STORED))
def test_reproduce_metrics_are_unchanged(name: str) -> None:
    sc = load_scenario(name)
    if sc["plant.kind"] == "mujoco" and importlib.util.find_spec("mujoco") is None:
        pytest.skip("needs the physics extra")
    ours = jsonable(run(sc).metrics)
    theirs = STORED[name]
    assert sorted(ours) == sorted(theirs)
    for key, want in theirs.items():
        got = ours[key]
        if isinstance(want, float) and isinstance(got, float):
            assert math.isclose(got, want, rel_tol=RTOL, abs_tol=ATOL), (key, got, want)
        else:
            assert got == want, (key, got, want)
