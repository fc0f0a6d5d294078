"""The fleets' numbers do not move: every bundled fleet scenario's metrics of ``ringnav run``
(:func:`ringnav.drivers.fleet_run.run_fleet`, the compiled fleet kernel when numba is
installed, else the numpy loop) against a stored copy (tests/data/fleet-metrics.json), to
1e-12 (relative, or absolute for the gap errors and final errors that end near zero).
Without numba (the core-only pass) the runs are skipped: the numpy loop would take minutes,
and tests/fleet/test_fleet_engines.py holds it to the kernel to 1e-12.

A refactor of the fleet model, its kernel or the robot model under it must leave these
unchanged; a deliberate change of a number regenerates the copy and says why in
docs/FLEET.md. Regenerate with::

    python -c "import json; from ringnav.batch import has_numba
from ringnav.drivers.fleet_run import run_fleet; \\
    from ringnav.metrics import jsonable; from ringnav.scenarios.loader import load_scenario; \\
    print(json.dumps({n: jsonable(run_fleet(load_scenario(n)).metrics) for n in \\
    ['fleet-50', 'fleet-merge', 'fleet-replica', 'fleet-splay', 'fleet-study']}, \\
    indent=1, sort_keys=True))" > tests/data/fleet-metrics.json
"""

from __future__ import annotations

import importlib.util
import json
import math
from pathlib import Path
from typing import Any

import pytest

from ringnav.batch import has_numba
from ringnav.drivers.fleet_run import run_fleet
from ringnav.metrics import jsonable
from ringnav.scenarios.loader import bundled_names, load_scenario

STORED: dict[str, dict[str, Any]] = json.loads(
    (Path(__file__).parents[1] / "data" / "fleet-metrics.json").read_text("utf-8")
)
RTOL = ATOL = 1e-12


def _same(got: Any, want: Any, where: str) -> None:
    """``got`` equals ``want`` to RTOL/ATOL (floats), key by key and item by item."""
    if isinstance(want, dict):
        assert isinstance(got, dict), where
        assert sorted(got) == sorted(want), where
        for key, value in want.items():
            _same(got[key], value, f"{where}.{key}")
    elif isinstance(want, list):
        assert isinstance(got, list), where
        assert len(got) == len(want), where
        for i, (a, b) in enumerate(zip(got, want, strict=True)):
            _same(a, b, f"{where}[{i}]")
    elif isinstance(want, float) and isinstance(got, float):
        assert math.isclose(got, want, rel_tol=RTOL, abs_tol=ATOL), (where, got, want)
    else:
        assert got == want, (where, got, want)


def test_the_stored_copy_covers_every_bundled_fleet() -> None:
    fleets = [n for n in bundled_names() if load_scenario(n)["scenario.kind"] == "fleet"]
    assert sorted(STORED) == sorted(fleets)


def test_the_comparison_sees_a_change_in_a_robot() -> None:
    """A change of one robot's metric in the last digits that matter is seen."""
    want = STORED["fleet-splay"]
    got = json.loads(json.dumps(want))
    got["robots"][2]["peak_abs_v"] *= 1.0 + 1e-10
    with pytest.raises(AssertionError):
        _same(got, want, "fleet-splay")
    _same(json.loads(json.dumps(want)), want, "fleet-splay")


@pytest.mark.slow
@pytest.mark.skipif(
    not has_numba(),
    reason="the numpy loop takes 8-40 s per fleet; test_fleet_engines.py holds it to the kernel",
)
@pytest.mark.parametrize("name", sorted(STORED))
def test_fleet_metrics_are_unchanged(name: str) -> None:
    sc = load_scenario(name)
    if sc["plant.kind"] == "mujoco" and importlib.util.find_spec("mujoco") is None:
        pytest.skip("needs the physics extra")
    _same(jsonable(run_fleet(sc).metrics), STORED[name], name)
