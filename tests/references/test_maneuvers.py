"""Lane changes and ring exits (the paper's future work)."""

import numpy as np
import pytest

from ringnav.core.errors import ConfigError
from ringnav.drivers.runner import run
from ringnav.references import Ring, VanDerPol
from ringnav.references.exit import MODE, RingExit
from ringnav.references.lanes import LaneChangingVanDerPol
from ringnav.scenarios import load_scenario
from ringnav.sim import SimConfig, simulate_reference

BASE = VanDerPol(mu=1.0, eps=0.8, ring=Ring(rho=2.0))


@pytest.mark.parametrize("direction", ["cw", "ccw"])
def test_lane_change_turn_rate_is_the_heading_derivative(direction: str) -> None:
    base = VanDerPol(mu=1.0, eps=0.8, ring=Ring(rho=2.0, direction=direction))
    lanes = ((3.0, base.ring.with_radius(2.6)), (10.0, base.ring.with_radius(1.7)))
    ref = LaneChangingVanDerPol(base=base, schedule=lanes, duration=3.0)
    assert ref.ring == Ring(rho=1.7, direction=direction)
    tr = simulate_reference(ref, np.array([2.0, 0.0]), SimConfig(t_final=20.0, dt=1e-3))
    h = tr.dt
    dtheta = np.gradient(tr.theta_r, h)
    np.testing.assert_allclose(dtheta[2:-2], tr.omega_r[2:-2], atol=1e-5)
    r = np.hypot(tr.x_r, tr.y_r)
    assert r[round(2.9 / h)] == pytest.approx(2.0, abs=1e-6)
    assert r[round(9.5 / h)] == pytest.approx(2.6, abs=1e-2)
    assert r[-1] == pytest.approx(1.7, abs=1e-4)


def test_lane_schedule_validation() -> None:
    with pytest.raises(ConfigError, match=r"^schedule: "):
        LaneChangingVanDerPol.from_radii(base=BASE, schedule=((3.0, 2.6), (4.0, 1.7)), duration=3.0)
    with pytest.raises(ConfigError, match=r"^schedule: "):
        LaneChangingVanDerPol.from_radii(base=BASE, schedule=((3.0, -1.0),), duration=3.0)
    # Lanes are rings around the same centre, in the same direction.
    moved = Ring(cx=1.0, rho=2.6)
    with pytest.raises(ConfigError, match=r"^schedule: "):
        LaneChangingVanDerPol(base=BASE, schedule=((3.0, moved),), duration=3.0)
    reverse = Ring(rho=2.6, direction="ccw")
    with pytest.raises(ConfigError, match=r"^schedule: "):
        LaneChangingVanDerPol(base=BASE, schedule=((3.0, reverse),), duration=3.0)


def test_exit_is_continuous_then_straight() -> None:
    ref = RingExit(ring=BASE, angle=0.0, after=4.0, ramp=1.5)
    s0 = ref.initial_state(np.array([0.0, 2.0]))
    tr = simulate_reference(ref, s0, SimConfig(t_final=12.0, dt=1e-3))
    # heading and turn rate continuous through the switch: no jump above one step's change
    assert np.max(np.abs(np.diff(tr.theta_r))) < 2e-3
    assert np.max(np.abs(np.diff(tr.omega_r))) < 2e-3
    # the switch happens at the first pass of polar angle 0 after 4 s (clockwise from the top:
    # polar angle 0 is reached at t = pi / 2 + 2 pi k), then the path straightens
    phi = np.arctan2(tr.y_r, tr.x_r)
    k_exit = int(np.argmax(np.abs(tr.omega_r) < 0.999))
    assert tr.t[k_exit] == pytest.approx(0.5 * np.pi + 2 * np.pi, abs=0.01)
    assert abs(phi[k_exit]) < 0.01
    tail = tr.t > tr.t[k_exit] + 1.6
    assert np.ptp(tr.theta_r[tail]) < 1e-12
    assert np.all(tr.omega_r[tail] == 0.0)
    assert np.hypot(tr.x_r[-1], tr.y_r[-1]) > 6.0


def test_exit_waits_for_after() -> None:
    ref = RingExit(ring=BASE, angle=0.0, after=8.0, ramp=1.0)
    s0 = ref.initial_state(np.array([0.0, 2.0]))
    tr = simulate_reference(ref, s0, SimConfig(t_final=16.0, dt=1e-3))
    k_exit = int(np.argmax(np.abs(tr.omega_r) < 0.999))
    # first crossing of angle 0 after 8 s: t = pi / 2 + 4 pi = 14.14 s
    assert tr.t[k_exit] == pytest.approx(0.5 * np.pi + 4 * np.pi, abs=0.01)
    assert MODE == 4


def test_exit_scenario_closed_loop_tracks_through_the_exit() -> None:
    res = run(load_scenario("exit", ["sim.t_final=14", "sim.dt=0.002"]))
    tr = res.trajectory
    after_entry = tr.t > 5.0
    assert np.max(np.abs(tr.e1[after_entry]) + np.abs(tr.e2[after_entry])) < 1e-3
    assert np.max(np.abs(tr.e3[after_entry])) < 1e-3
    # leaves along the tangent at (2, 0), heading -pi/2, then the clothoid turns it by
    # kappa0 * ramp / 2 = (-1/2) * 1.5 / 2 = -0.375 rad before the straight
    assert np.hypot(tr.x[-1], tr.y[-1]) > 4.0
    final = -np.pi / 2 - 0.375
    assert abs(np.angle(np.exp(1j * (tr.theta[-1] - final)))) < 1e-3


def test_lane_change_scenario_follows_each_lane() -> None:
    res = run(load_scenario("lane-change", ["sim.dt=0.002"]))
    tr = res.trajectory
    r = np.hypot(tr.x, tr.y)
    assert r[tr.t == 11.0][0] == pytest.approx(2.0, abs=1e-3)
    assert r[tr.t == 26.0][0] == pytest.approx(2.6, abs=2e-2)
    assert res.metrics["final_radius_error"] < 1e-3


def test_maneuvers_need_the_vdp_reference() -> None:
    from ringnav.scenarios import build_loop

    with pytest.raises(ConfigError, match="maneuver"):
        build_loop(load_scenario("fig4-fair", ["maneuver.exit_angle=0"]))


@pytest.mark.parametrize(
    ("sets", "message"),
    [
        (["maneuver.exit_ramp=0"], "maneuver.exit_ramp: must be > 0, got 0.0"),
        (["maneuver.exit_after=-1"], "maneuver.exit_after: must be >= 0, got -1.0"),
        (
            ["maneuver.lanes=[[1, 2.5]]", "maneuver.lane_change_time=0"],
            "maneuver.lane_change_time: must be > 0, got 0.0",
        ),
        (["maneuver.lanes=[[1, -2.5]]"], "maneuver.lanes: must be > 0, got -2.5"),
    ],
)
def test_the_loader_names_the_scenario_key_of_a_model_field(sets: list[str], message: str) -> None:
    # RingExit and LaneChangingVanDerPol name their own fields (ramp, duration, schedule);
    # built from a scenario, the message names the key.
    from ringnav.scenarios import build_loop

    with pytest.raises(ConfigError) as info:
        build_loop(load_scenario("exit", sets))
    assert str(info.value) == message
