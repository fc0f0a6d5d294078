"""One run on the batch kernel (`simulate`'s default path) against the numpy engine.

The two share the model formulas but not the loop: the kernel's member loop
(compiled or interpreted) and the numpy engine's vectorized loop must record the
same time series, divergence and status, and `simulate` must fall back to the
numpy engine for anything the kernel does not model.
"""

from __future__ import annotations

import dataclasses
import importlib.util

import numpy as np
import pytest

from ringnav.batch.single import simulate_single
from ringnav.controllers.base import InputLimits
from ringnav.core.errors import ConfigError
from ringnav.dispatch import simulate
from ringnav.scenarios.build import build_loop, build_sim
from ringnav.scenarios.loader import load_scenario
from ringnav.sim.trajectory import SIGNALS

CASES = [
    ("fig2", []),
    ("fig3", ["controller.sign=implicit"]),
    ("fig3", ["controller.sign=saturation", "controller.phi=0.05", "reference.direction=ccw"]),
    ("fig4", []),
    ("fig4-fair", ["sim.dt=0.002", "sim.max_step=0.0005"]),
    (
        "fig2",
        [
            "disturbance.kind=random",
            "disturbance.d1_amplitude=0.3",
            "disturbance.d2_amplitude=0.2",
            "disturbance.hold=0.37",
            "disturbance.seed=4",
        ],
    ),
    ("fig2", ["reference.v_max=1.5", "reference.omega_max=2.0"]),
    ("fig3", ["reference.omega_max=1.2", "controller.sign=implicit", "robot.x0=-6"]),
    ("fig2", ["reference.v_max=0.8", "reference.direction=ccw", "reference.x0=5"]),
    ("fig3", ["controller.sign=implicit", "controller.observer_gain=1", "sim.dt=0.01"]),
    ("fig3", ["controller.sign=implicit", "controller.observer_gain=0.5", "reference.v_max=1"]),
    ("lane-change", ["maneuver.lanes=[[0.5, 2.5]]", "maneuver.lane_change_time=1.5"]),
    (
        "lane-change",
        [
            "maneuver.lanes=[[0.2, 1.6], [1.0, 2.4], [2.0, 2.1]]",
            "maneuver.lane_change_time=0.7",
            "reference.direction=ccw",
            "controller.observer_gain=1",
        ],
    ),
    # The ring exit (switching at about 2.5 s), also after a lane change.
    ("exit", ["maneuver.exit_angle=1.5", "maneuver.exit_after=1", "maneuver.exit_ramp=0.5"]),
    (
        "exit",
        [
            "maneuver.exit_angle=1.5",
            "maneuver.exit_after=1",
            "maneuver.exit_ramp=0.5",
            "maneuver.lanes=[[0.5, 2.5]]",
            "maneuver.lane_change_time=1",
            "controller.observer_gain=1",
            "disturbance.kind=sinusoid",
            "disturbance.d1_amplitude=0.1",
        ],
    ),
]
HAS_NUMBA = importlib.util.find_spec("numba") is not None


def _loop(name: str, sets: list[str], t_final: float = 3.0):  # type: ignore[no-untyped-def]
    sc = load_scenario(name, [*sets, f"sim.t_final={t_final}"])
    return build_loop(sc), build_sim(sc)


@pytest.mark.parametrize(("name", "sets"), CASES)
def test_kernel_records_what_the_numpy_engine_records(name: str, sets: list[str]) -> None:
    loop, config = _loop(name, sets)
    ref = simulate(loop, config, engine="numpy")
    for compiled in (False, *((True,) if HAS_NUMBA else ())):
        got = simulate_single(loop, config, compiled=compiled)
        assert got is not None
        assert got.status == ref.status == "ok"
        assert list(got.signals) == list(SIGNALS)
        for key in SIGNALS:
            np.testing.assert_allclose(
                got.signals[key], ref.signals[key], rtol=1e-9, atol=1e-9, err_msg=key
            )
    if name == "exit":  # the reference did leave the ring for a straight road
        assert ref.signals["omega_r"][-1] == 0.0  # on the ring it is about -1 rad/s
        assert ref.signals["v_r"][-1] > 1.0


@pytest.mark.skipif(not HAS_NUMBA, reason="needs the fast extra")
def test_compiled_equals_interpreted() -> None:
    loop, config = _loop("fig3", ["controller.sign=implicit"], t_final=2.0)
    a = simulate_single(loop, config, compiled=True)
    b = simulate_single(loop, config, compiled=False)
    assert a is not None and b is not None  # noqa: PT018
    for key in SIGNALS:
        np.testing.assert_allclose(a.signals[key], b.signals[key], rtol=1e-13, atol=1e-13)


def test_simulate_uses_the_kernel_and_falls_back_to_numpy() -> None:
    loop, config = _loop("fig2", [], t_final=0.5)
    auto = simulate(loop, config)
    kernel = simulate(loop, config, engine="kernel")
    np.testing.assert_array_equal(auto.signals["e1"], kernel.signals["e1"])
    several = dataclasses.replace(loop, q0=np.stack((loop.q0, loop.q0)))
    assert simulate_single(several, config) is None
    with pytest.raises(ConfigError, match="engine"):
        simulate(several, config, engine="kernel")
    exits = build_loop(load_scenario("exit", ["sim.t_final=0.5"]))
    assert simulate_single(exits, config) is not None
    s0 = exits.s0.copy()
    s0[4] = 1.0  # a ring exit started on its exit path: the numpy engine's
    assert simulate_single(dataclasses.replace(exits, s0=s0), config) is None
    five = "maneuver.lanes=[[0.1, 2.1], [0.2, 2.2], [0.3, 2.3], [0.4, 2.4], [0.5, 2.5]]"
    lanes = ["maneuver.lane_change_time=0.05", "sim.t_final=0.5"]
    assert simulate_single(build_loop(load_scenario("lane-change", [five, *lanes])), config) is None
    four = "maneuver.lanes=[[0.1, 2.1], [0.2, 2.2], [0.3, 2.3], [0.4, 2.4]]"
    assert simulate_single(build_loop(load_scenario("lane-change", [four, *lanes])), config)
    with pytest.raises(ConfigError, match="engine"):
        simulate(loop, config, engine="gpu")


LIMITS = [
    InputLimits(max_v=1.0, max_omega=2.0),
    InputLimits(max_v=3.0, max_omega=4.0, max_wheel_speed=20.0),
    InputLimits(max_v=0.8, max_omega=1.0, max_wheel_speed=9.0, wheel_separation=0.3),
]


@pytest.mark.parametrize("limits", LIMITS)
@pytest.mark.parametrize(
    ("name", "sets"),
    [
        ("fig2", []),
        ("fig3", ["controller.sign=implicit", "controller.observer_gain=1"]),
        ("lane-change", ["maneuver.lanes=[[0.5, 2.5]]", "maneuver.lane_change_time=1"]),
    ],
)
def test_kernel_applies_the_input_limits_as_the_numpy_engine(
    limits: InputLimits, name: str, sets: list[str]
) -> None:
    loop, config = _loop(name, sets)
    limited = dataclasses.replace(loop, limits=limits)
    ref = simulate(limited, config, engine="numpy")
    assert np.max(np.abs(ref.v)) <= limits.max_v
    free = simulate(loop, config, engine="numpy")
    assert np.max(np.abs(free.v)) > limits.max_v  # the limits are active
    for compiled in (False, *((True,) if HAS_NUMBA else ())):
        got = simulate_single(limited, config, compiled=compiled)
        assert got is not None
        assert got.status == ref.status == "ok"
        for key in SIGNALS:
            np.testing.assert_allclose(
                got.signals[key], ref.signals[key], rtol=1e-9, atol=1e-9, err_msg=key
            )


def test_divergence_is_recorded_as_by_the_numpy_engine() -> None:
    loop, config = _loop("fig2", ["reference.eps=100", "reference.x0=30", "reference.y0=1"], 1.0)
    ref = simulate(loop, config, engine="numpy")
    got = simulate(loop, config)
    assert ref.status == got.status == "diverged"
    assert got.message == ref.message
    for key in SIGNALS:
        np.testing.assert_array_equal(np.isnan(got.signals[key]), np.isnan(ref.signals[key]))
