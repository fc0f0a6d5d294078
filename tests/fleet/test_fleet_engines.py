"""The two fleet engines agree over the bundled fleets' full length: ``ringnav run`` on the
compiled fleet kernel and on the numpy loop (:func:`ringnav.drivers.fleet_run.run_fleet`,
``engine="numpy"``), every recorded signal and every metric to 1e-12.

The filter's projection can grow an ulp of difference (docs/FLEET.md, At scale), so this
holds only while both engines run one source with the same elementary functions and the
same operations in the same order (``y2 * y2``, not ``y**4``, in ``vdp_turn_rate``: numpy's
``**`` calls ``pow`` where the kernel multiplies). ``fleet-50`` runs its first 60 s of 120
(the numpy loop of 50 robots takes 30 s or more for the whole run; the admission of the
held robots is under way by then); the others run in full. ``fleet-replica`` is the MuJoCo
runtime, a third loop with its own test (test_fleet_replica.py).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from ringnav.batch import has_numba
from ringnav.drivers.fleet_run import run_fleet
from ringnav.metrics import jsonable
from ringnav.scenarios.loader import load_scenario

ATOL = RTOL = 1e-12
CASES: dict[str, list[str]] = {
    "fleet-50": ["sim.t_final=60"],
    "fleet-merge": [],
    "fleet-splay": [],
    "fleet-study": [],
}


def _leaves(value: Any, where: str = "") -> dict[str, Any]:
    if isinstance(value, dict):
        return {
            k: v for key, item in value.items() for k, v in _leaves(item, f"{where}.{key}").items()
        }
    if isinstance(value, list):
        return {
            k: v for i, item in enumerate(value) for k, v in _leaves(item, f"{where}[{i}]").items()
        }
    return {where: value}


@pytest.mark.slow
@pytest.mark.skipif(not has_numba(), reason="numba not installed")
@pytest.mark.parametrize("name", sorted(CASES))
def test_kernel_and_numpy_loop_agree_over_the_bundled_fleet(name: str) -> None:
    sc = load_scenario(name, CASES[name])
    kernel, numpy = run_fleet(sc), run_fleet(sc, engine="numpy")
    a, b = kernel.trajectory, numpy.trajectory
    assert a.status == b.status == "ok"
    np.testing.assert_array_equal(a.t, b.t)
    for sig, ref in b.signals.items():
        ours = np.asarray(a.signals[sig])
        diff = ours - ref
        if sig == "theta":  # both unwrapped; compare as angles all the same
            diff = np.angle(np.exp(1j * diff))
        err = float(np.max(np.abs(diff))) if diff.size else 0.0
        assert err <= ATOL, f"{name}: {sig} differs by {err:.3g}"
    ma, mb = _leaves(jsonable(kernel.metrics)), _leaves(jsonable(numpy.metrics))
    assert sorted(ma) == sorted(mb)
    for key, want in mb.items():
        got = ma[key]
        if isinstance(want, float) and isinstance(got, float):
            same = math.isclose(got, want, rel_tol=RTOL, abs_tol=ATOL)
            assert same or (math.isnan(got) and math.isnan(want)), (name, key, got, want)
        else:
            assert got == want, (name, key, got, want)
    # What fleet-50's shortened run is there for happens within it: robots are held and
    # released (admission), and the filter acts.
    if name == "fleet-50":
        held = b.signals["lambda"] == 0.0
        assert held.any(axis=1).sum() >= 10
        assert np.any(held[:, :-1] & ~held[:, 1:])
        assert np.max(b.signals["filtered"]) == 1.0
