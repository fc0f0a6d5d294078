"""Admission (docs/FLEET.md): entering references wait off the ring until their slot comes by."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ringnav.drivers.fleet_run import run_fleet
from ringnav.fleet import Fleet
from ringnav.fleet.model import ADMITTED, APPROACH, HOLD, arrival_lead, entry_step, governed_field
from ringnav.fleet.phase import polar_phase
from ringnav.scenarios.build_fleet import build_fleet
from ringnav.scenarios.loader import load_scenario


def _fleet(hold_gap: float) -> Fleet:
    sc = load_scenario("fleet-splay", [f"fleet.hold_gap={hold_gap}"])
    return build_fleet(sc).fleet


def test_without_admission_every_robot_is_admitted_from_the_start() -> None:
    s = np.array([[2.0, 0.0], [5.0, 0.0], [0.5, 0.0]])
    stage, lead = _fleet(0.0).admission_start(s)
    assert np.all(stage == ADMITTED)
    assert np.all(lead == 0.0)


def test_a_reference_holds_within_hold_gap_and_is_released_when_its_slot_comes_by() -> None:
    fleet = _fleet(0.6)
    # robot 0 on the ring (heard), robot 1 far out, robot 2 within hold_gap of the ring
    s = np.array([[2.0, 0.0], [6.0, 0.0], [0.0, 2.5]])
    stage, lead = fleet.admission_start(s)
    assert stage.tolist() == [ADMITTED, APPROACH, APPROACH]
    order, psi, delta = fleet.slots(s)
    heard = np.array([1.0, 0.0, 0.0])
    stage, lead = fleet.admit(s, order, psi, delta, heard, stage, lead)
    assert stage[1] == APPROACH  # still 4 m off the ring
    assert stage[2] in (HOLD, ADMITTED)
    assert lead[2] != 0.0  # its predicted arrival lead is computed once, when it holds
    # held, its reference does not move: lambda = 0
    held = stage == HOLD
    v_r = np.ones(3)
    lam = fleet.scales(s, psi, order, delta, v_r, v_r, heard, held)
    assert np.all(lam[held] == 0.0)
    assert np.all(lam[~held] > 0.0)
    # it is released exactly when its predicted arrival error falls in [-join_phase, 0]:
    # sweep robot 0 (the heard one) round the ring and record where robot 2 is released
    released = []
    for a in np.linspace(0.0, 2.0 * np.pi, 721):
        s2 = s.copy()
        s2[0] = 2.0 * np.cos(a), 2.0 * np.sin(a)
        st, _ = fleet.admit(s2, order, fleet.phases(s2, order, psi), delta, heard,
                            np.array([ADMITTED, APPROACH, HOLD]), lead)  # fmt: skip
        released.append(st[2] == ADMITTED)
    share = np.mean(released)
    # the release window is join_phase wide out of a full turn
    assert 0.5 * fleet.join_phase / (2 * np.pi) < share < 1.5 * fleet.join_phase / (2 * np.pi)


def test_a_scattered_fleet_of_20_enters_through_admission_without_collision() -> None:
    # the bundled scale case (fleet-50) with 20 robots and a shorter run
    sc = load_scenario("fleet-50", ["fleet.n=20", "sim.t_final=70.0"])
    assert sc["fleet.hold_gap"] > 0.0
    res = run_fleet(sc)
    m = res.metrics
    assert m["collisions"] == 0
    assert m["min_distance"] > 2 * sc["fleet.radius"]
    assert m["time_to_spacing"] < 70.0
    assert m["final_max_gap_error_deg"] < 2.0
    lam = res.trajectory.signals["lambda"]
    waited = np.any(lam == 0.0, axis=1)
    assert waited.sum() >= 10  # most robots held off the ring for a while
    assert np.all(lam[:, -1] > 0.0)  # and every one was released
    # within about one lap of the fleet, 2 pi / mu (plus the anchor's shifts as others join)
    wait = np.sum(lam == 0.0, axis=1) * sc["sim.dt"]
    assert wait.max() <= 1.25 * 2.0 * np.pi / sc["reference.mu"]
    assert np.all(res.trajectory.signals["heard"][:, -1] == 1.0)


def test_a_held_robot_is_released_only_inside_its_arrival_window() -> None:
    """The release window's edges: a held robot is released exactly where its predicted
    arrival error ``wrap(e + lead)`` (``e`` its slot's phase error against the one heard
    robot, computed here from the phases) lies in ``[-join_phase, 0]``, and over a full turn
    of the heard robot the window is ``join_phase`` wide (to two steps of the sweep)."""
    fleet = _fleet(0.6)
    s = np.array([[2.0, 0.0], [6.0, 0.0], [0.0, 2.5]])
    stage, lead = fleet.admission_start(s)
    order, psi, delta = fleet.slots(s)
    heard = np.array([1.0, 0.0, 0.0])
    _, lead = fleet.admit(s, order, psi, delta, heard, stage, lead)
    assert lead[2] != 0.0
    k0, k2 = (int(np.flatnonzero(order == r)[0]) for r in (0, 2))
    angles = np.linspace(0.0, 2.0 * np.pi, 2881)[:-1]
    step = angles[1] - angles[0]
    arrivals, released = [], []
    for a in angles:
        s2 = s.copy()
        s2[0] = 2.0 * np.cos(a), 2.0 * np.sin(a)
        phases = fleet.phases(s2, order, psi)
        st, _ = fleet.admit(s2, order, phases, delta, heard,
                            np.array([ADMITTED, APPROACH, HOLD]), lead)  # fmt: skip
        e = (phases[k2] + delta[k2]) - (phases[k0] + delta[k0])
        arrivals.append(np.angle(np.exp(1j * (e + lead[2]))))
        released.append(st[2] == ADMITTED)
    arrival, out = np.array(arrivals), np.array(released)
    assert out.any()
    assert np.all(arrival[out] <= 1e-12)
    assert np.all(arrival[out] >= -fleet.join_phase - 1e-12)
    assert abs(out.sum() * step - fleet.join_phase) <= 2.0 * step


@pytest.mark.parametrize("name", ["fleet-50", "fleet-splay"])
@pytest.mark.parametrize("angle", [0.3, 2.0, 4.0])
def test_the_predicted_arrival_lead_is_the_reference_run_alone(name: str, angle: float) -> None:
    """``arrival_lead`` against an independent integration (scipy, tolerance 1e-12) of the
    governed reference released ``hold_gap`` = 1 m outside the ring: its phase advance less
    ``mu T`` at the first step of the prediction (``entry_step``) within the join band."""
    p = build_fleet(load_scenario(name, ["fleet.hold_gap=1.0"])).fleet.fleet_params()
    x0, y0 = p.cx + (p.rho + 1.0) * np.cos(angle), p.cy + (p.rho + 1.0) * np.sin(angle)
    h = float(entry_step(p.mu, p.eps, p.rho, min(p.hold_gap, 1.0)))

    def rhs(_t: float, z: np.ndarray) -> list[float]:
        return list(governed_field(z[0], z[1], p))

    def band(_t: float, z: np.ndarray) -> float:
        return abs(np.hypot(z[0] - p.cx, z[1] - p.cy) - p.rho) - p.join_band * p.rho

    band.terminal = True  # type: ignore[attr-defined]
    hit = solve_ivp(rhs, (0.0, 200.0), [x0, y0], events=band, rtol=1e-12, atol=1e-13)
    t_arrive = np.ceil(hit.t_events[0][0] / h) * h  # the prediction's step that is in
    run = solve_ivp(rhs, (0.0, t_arrive), [x0, y0], rtol=1e-12, atol=1e-13, dense_output=True)
    z = run.sol(np.linspace(0.0, t_arrive, 20001))
    psi = np.unwrap(polar_phase(z[0], z[1], p.cx, p.cy, p.sign))
    want = psi[-1] - psi[0] - p.mu * t_arrive
    # scipy's error and the governor's kinks: below 1e-4 rad; 1 % of mu T is 1e-3 rad or more
    assert arrival_lead(x0, y0, p) == pytest.approx(want, abs=3e-4)
    assert 0.01 * p.mu * t_arrive > 1e-3
