"""The fleet's formulas are one source: a seeded mutation of each changes both fleet engines.

Each mutation changes one expression of one model function, in that function's own code
object (its source with the expression replaced, compiled in its module's globals), so that
every caller sees it: the numpy fleet loop (:func:`ringnav.fleet.simulate_fleet` and
:func:`ringnav.fleet.metrics.fleet_metrics`) and the fleet kernel's source
(:mod:`ringnav.fleet.kernel`, run interpreted, ``backend="numpy"``; the compiled kernel is that
source compiled with the same functions). A formula still written twice, once in the kernel
and once in the model, would move one engine only. Both engines' records and metrics move,
and they still agree with each other. docs/EXTENDING.md lists these mutations.
"""

from __future__ import annotations

import inspect
import math
import textwrap
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from ringnav.fleet import metrics, model, phase, safety, simulate_fleet
from ringnav.fleet.batch import EPISODE_METRICS, pack_episode, record_episode
from ringnav.fleet.kernel import RECORD_SIGNALS
from ringnav.fleet.metrics import fleet_metrics
from ringnav.scenarios.build import build_sim
from ringnav.scenarios.build_fleet import build_fleet
from ringnav.scenarios.loader import load_scenario

#: Short seeded cases: 8 robots whose filter acts from the first sample; fleet-50's
#: admission with 6 robots, one of which holds at 1 s.
CASES = {
    "crowded": ("fleet-splay", ["sim.t_final=0.4", "fleet.n=8"]),
    "admission": ("fleet-50", ["fleet.n=6", "sim.t_final=1.2"]),
}

#: name: (the function, the expression, its mutant, the case).
MUTATIONS: dict[str, tuple[Callable[..., Any], str, str, str]] = {
    "reference rhs x 1.001": (
        model.scaled_field,
        "return lam * fx, lam * fy",
        "return 1.001 * lam * fx, 1.001 * lam * fy",
        "crowded",
    ),
    "re-timed reference speed x 1.001": (
        model.retime,
        "return lam * v_r, lam * omega_r",
        "return 1.001 * lam * v_r, lam * omega_r",
        "crowded",
    ),
    "gap error x 1.01 (a metric)": (
        metrics.gap_error,
        "return wrap(ahead - behind - target)",
        "return 1.01 * wrap(ahead - behind - target)",
        "crowded",
    ),
    "consensus K / 2 -> K / 2.02": (
        phase.consensus_slots,
        "(gain / 2.0) * (acc_a",
        "(gain / 2.02) * (acc_a",
        "crowded",
    ),
    "CBF bound b x 1.1": (
        safety.barrier_row,
        "0.5 * rate * (dist - dsafe)",
        "0.55 * rate * (dist - dsafe)",
        "crowded",
    ),
    "admission: held at 1.2 hold_gap": (
        model.hold_arrivals,
        "ring_offset(sa[r], sb[r], p) <= p.hold_gap",
        "ring_offset(sa[r], sb[r], p) <= 1.2 * p.hold_gap",
        "admission",
    ),
}


def _mutant_code(fn: Callable[..., Any], old: str, new: str) -> Any:
    """``fn``'s code with ``old`` replaced by ``new`` (once), compiled in ``fn``'s globals."""
    source = textwrap.dedent(inspect.getsource(fn))
    assert source.count(old) == 1, f"{fn.__name__}: {old!r} is not in its source once"
    namespace = dict(fn.__globals__)  # a copy: the module itself is not touched
    exec(compile(source.replace(old, new), inspect.getsourcefile(fn) or "", "exec"), namespace)
    return namespace[fn.__name__].__code__


def _run_both(case: str) -> tuple[dict[str, Any], np.ndarray, Any, dict[str, Any]]:
    """The numpy loop's signals and metrics, the kernel source's record and metrics row."""
    base, sets = CASES[case]
    sc = load_scenario(base, sets)
    setup, cfg = build_fleet(sc), build_sim(sc)
    traj = simulate_fleet(setup.fleet, setup.q0, setup.s0, cfg)
    m_np = fleet_metrics(traj, ring=setup.fleet.ring, mu=setup.fleet.oscillator.mu)
    rec, m_k, status = record_episode(
        pack_episode(setup.fleet, setup.q0, setup.s0), cfg, backend="numpy"
    )
    assert traj.status == status == "ok"
    return dict(traj.signals), rec, m_k, m_np


def _agree(run: tuple[dict[str, Any], np.ndarray, Any, dict[str, Any]]) -> None:
    """The two engines of one run agree: every recorded signal and streamed metric."""
    signals, rec, m_k, m_np = run
    for j, name in enumerate(RECORD_SIGNALS):
        ours, ref = rec[:, :, j].T, signals[name]
        diff = np.angle(np.exp(1j * (ours - ref))) if name == "theta" else ours - ref
        assert float(np.nanmax(np.abs(diff))) <= 1e-12, name
    for i, key in enumerate(EPISODE_METRICS):
        a, b = float(m_k[i]), float(m_np[key])
        assert (math.isnan(a) and math.isnan(b)) or a == pytest.approx(b, rel=1e-12, abs=1e-12)


def _moved(before: Any, after: Any) -> tuple[bool, bool]:
    """Whether the numpy loop's (signals, metrics) and the kernel's (record, metrics row)
    changed from ``before`` to ``after``."""
    sig0, rec0, mk0, mn0 = before
    sig1, rec1, mk1, mn1 = after
    numpy_moved = any(not np.array_equal(sig0[k], sig1[k], equal_nan=True) for k in sig0) or any(
        mn0[k] != mn1[k] for k in EPISODE_METRICS if not math.isnan(mn0[k])
    )
    kernel_moved = not np.array_equal(rec0, rec1, equal_nan=True) or not np.array_equal(
        mk0, mk1, equal_nan=True
    )
    return numpy_moved, kernel_moved


@pytest.fixture(scope="module")
def unmutated() -> dict[str, Any]:
    return {case: _run_both(case) for case in CASES}


@pytest.mark.parametrize("name", sorted(MUTATIONS))
def test_a_mutation_of_the_one_source_moves_both_engines(
    name: str, unmutated: dict[str, Any], monkeypatch: pytest.MonkeyPatch
) -> None:
    fn, old, new, case = MUTATIONS[name]
    before = unmutated[case]
    _agree(before)
    monkeypatch.setattr(fn, "__code__", _mutant_code(fn, old, new))
    after = _run_both(case)
    assert _moved(before, after) == (True, True), name
    _agree(after)  # ... and the engines still agree: they run the one mutated function


def test_the_kernel_calls_the_model_functions() -> None:
    """What the kernel source calls is the model's function object, not a copy of it."""
    from ringnav.fleet import coordinate, kernel, simulate

    shared = (
        (model, ("reference_rate", "scaled_field", "oscillator_field", "scale", "retime")),
        (model, ("healthy", "start_joins_stage", "admit", "join_step")),
        (metrics, ("gap_error", "in_contact", "contact_bound", "circulates", "slowdown")),
        (metrics, ("speed_cut", "deceleration")),
        (phase, ("consensus_slots", "heard_links", "polar_phase", "turn_nearest")),
        (safety, ("filter_inputs",)),
    )
    for module, names in shared:
        for name in names:
            assert getattr(kernel, name) is getattr(module, name), name
    assert coordinate.retime is model.retime
    assert simulate.healthy is model.healthy
