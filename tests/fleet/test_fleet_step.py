"""The numpy fleet loop one sample at a time: ``fleet_init``, ``fleet_decide``, ``fleet_advance``
(:mod:`ringnav.fleet.simulate`) driven from outside reproduce :func:`ringnav.fleet.simulate_fleet`
bit for bit, and the inputs a driver puts in the decision are the ones the robots apply (what
an environment's ``step`` does with its actions)."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from ringnav.fleet import simulate_fleet
from ringnav.fleet.simulate import fleet_advance, fleet_decide, fleet_init
from ringnav.plants.unicycle import THETA, X, Y
from ringnav.scenarios.build import build_sim
from ringnav.scenarios.build_fleet import build_fleet
from ringnav.scenarios.loader import load_scenario
from ringnav.sim.loop import SimConfig


def _setup(sets: list[str]) -> tuple[Any, SimConfig]:
    sc = load_scenario("fleet-50", ["fleet.n=6", *sets])  # held robots, the filter
    return build_fleet(sc), build_sim(sc)


def test_stepping_from_outside_is_the_loop() -> None:
    setup, cfg = _setup(["sim.t_final=1.2"])
    traj = simulate_fleet(setup.fleet, setup.q0, setup.s0, cfg)
    state, slots = fleet_init(setup.fleet, setup.q0, setup.s0)
    for k in range(cfg.n_steps + 1):
        assert state.k == k
        np.testing.assert_array_equal(state.q[:, X], traj.signals["x"][:, k])
        np.testing.assert_array_equal(state.q[:, Y], traj.signals["y"][:, k])
        c = fleet_decide(setup.fleet, state, slots, cfg.dt)
        np.testing.assert_array_equal(c.u[:, 0], traj.signals["v"][:, k])
        np.testing.assert_array_equal(c.lam, traj.signals["lambda"][:, k])
        if k < cfg.n_steps:
            state = fleet_advance(setup.fleet, state, slots, c, cfg)
    assert (traj.signals["lambda"] == 0.0).any()  # a robot is held within the run


def test_the_inputs_of_the_decision_are_applied() -> None:
    setup, cfg = _setup(["sim.t_final=0.2"])
    state, slots = fleet_init(setup.fleet, setup.q0, setup.s0)
    c = fleet_decide(setup.fleet, state, slots, cfg.dt)
    stopped = fleet_advance(
        setup.fleet, state, slots, dataclasses.replace(c, u=np.zeros_like(c.u)), cfg
    )
    np.testing.assert_array_equal(stopped.q[:, :THETA], state.q[:, :THETA])  # no disturbance
    moved = fleet_advance(setup.fleet, state, slots, c, cfg)
    assert np.all(np.hypot(*(moved.q[:, :THETA] - state.q[:, :THETA]).T) > 0.0)
    np.testing.assert_array_equal(stopped.s, moved.s)  # the references do not see the robots
