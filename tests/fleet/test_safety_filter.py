"""The CBF filter: an exact QP, the input box, and no collision where it acts."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize

from ringnav.drivers.fleet_run import run_fleet
from ringnav.fleet import SafetyFilter, project_polygon
from ringnav.scenarios.loader import load_scenario


def test_projection_is_the_exact_qp_minimum() -> None:
    rng = np.random.default_rng(0)
    for _ in range(60):
        a = rng.normal(size=(5, 2))
        b = rng.normal(size=5) + 0.5
        z0 = rng.normal(size=2) * 3
        z, ok = project_polygon(z0, a, b)
        if not ok:
            continue
        ref = minimize(
            lambda x, z0=z0: np.sum((x - z0) ** 2),
            np.zeros(2),
            constraints=[{"type": "ineq", "fun": lambda x, a=a, b=b: b - a @ x}],
            method="SLSQP",
            options={"ftol": 1e-12, "maxiter": 500},
        )
        if ref.success and np.all(a @ ref.x <= b + 1e-7):
            assert np.sum((z - z0) ** 2) <= np.sum((ref.x - z0) ** 2) + 1e-7
        assert np.all(a @ z <= b + 1e-9 * (1 + np.abs(b)))


def test_a_feasible_input_is_returned_unchanged() -> None:
    z0 = np.array([0.3, -0.1])
    z, ok = project_polygon(z0, np.array([[1.0, 0.0]]), np.array([1.0]))
    assert ok
    assert np.array_equal(z, z0)


def test_the_filter_keeps_the_input_box() -> None:
    guard = SafetyFilter(safe_distance=0.5, lookahead=0.05, rate=2.0, v_limit=0.8, omega_limit=2.0)
    # Two robots 0.6 m apart, heading at each other at full speed.
    q = np.array([[0.0, 0.0, 0.0], [0.6, 0.0, np.pi]])
    u, changed, infeasible = guard.apply(q, np.array([[0.8, 0.0], [0.8, 0.0]]))
    assert changed.all()
    assert np.all(np.abs(u[:, 0]) <= 0.8 + 1e-12)
    assert np.all(np.abs(u[:, 1]) <= 2.0 + 1e-12)
    a, b = guard.constraints(q)
    z = np.stack((u[:, 0], 0.05 * u[:, 1]), axis=-1)
    assert np.all(np.einsum("ijk,ik->ij", a, z) <= b + 1e-9) or infeasible.any()


def test_fleet_splay_is_collision_free_and_the_filter_is_why() -> None:
    sets = ["sim.t_final=12.0", "sim.dt=0.02", "sim.max_step=0.02"]
    on = run_fleet(load_scenario("fleet-splay", sets)).metrics
    off = run_fleet(load_scenario("fleet-splay", [*sets, "fleet.safety=false",
                                  "fleet.lookahead=0.05"])).metrics  # fmt: skip
    assert on["collisions"] == 0
    assert on["min_distance"] >= 0.5 * 0.98  # 2 (radius + margin), sampled-data slack
    assert on["filter_activity"] > 0.0
    assert off["min_distance"] < on["min_distance"]
    assert len(on["robots"]) == 5
    assert on["robots"][0]["status"] == "ok"


@pytest.mark.parametrize("name", ["fleet-splay", "fleet-merge", "fleet-50"])
def test_bundled_fleets_load_and_build(name: str) -> None:
    from ringnav.scenarios.build_fleet import build_fleet

    setup = build_fleet(load_scenario(name))
    assert setup.q0.shape[0] == load_scenario(name)["fleet.n"]


def test_head_on_each_robot_closes_at_half_the_barrier_rate() -> None:
    """The barrier's rate, analytically: two robots head-on on the x axis, both asking to
    close faster than allowed, each gets ``v = (gamma / 2) h`` exactly, ``h = d - D`` the
    projection points' margin, so that ``dh/dt = -gamma h`` (the condition with equality)."""
    rate, dsafe, ahead = 3.0, 0.5, 0.05
    guard = SafetyFilter(safe_distance=dsafe, lookahead=ahead, rate=rate)
    for gap in (0.7, 1.0, 2.5):
        q = np.array([[0.0, 0.0, 0.0], [gap, 0.0, np.pi]])
        u, changed, infeasible = guard.apply(q, np.array([[5.0, 0.0], [5.0, 0.0]]))
        h = (gap - 2.0 * ahead) - dsafe
        assert changed.all()
        assert not infeasible.any()
        np.testing.assert_allclose(u[:, 0], 0.5 * rate * h, rtol=1e-12)
        np.testing.assert_allclose(u[:, 1], 0.0, atol=1e-12)
