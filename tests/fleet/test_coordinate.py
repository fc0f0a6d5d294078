"""The fleet's per-sample coordination, as the replica's runtime uses it, is the fleet engine's.

A loop built on :func:`ringnav.fleet.coordinate.coordinate` with the fleet
engine's integration reproduces :func:`ringnav.fleet.simulate.simulate_fleet`
bit for bit, in a merge (a robot joins, the filter acts) and with admission (a
robot is held outside the ring). The engine calls ``coordinate`` itself; what
this pins is that the replica's runtime, which integrates the references on its
own, gets from ``Coordinated`` everything the engine's integration uses.
"""

from __future__ import annotations

import numpy as np
import pytest

from ringnav.core.angles import wrap
from ringnav.fleet.coordinate import coordinate, start_joins
from ringnav.fleet.simulate import simulate_fleet
from ringnav.plants.unicycle import THETA, unicycle_rhs
from ringnav.references.base import FloatArray
from ringnav.scenarios.build import build_sim
from ringnav.scenarios.build_fleet import build_fleet
from ringnav.scenarios.loader import load_scenario
from ringnav.sim.rk4 import rk4_step


@pytest.mark.parametrize(
    ("name", "sets"),
    [
        ("fleet-merge", ["sim.t_final=6", "fleet.join_time=0.5"]),
        ("fleet-splay", ["sim.t_final=3", "fleet.coupling=all", "fleet.gain=1.0"]),
        ("fleet-50", ["sim.t_final=10", "fleet.n=6"]),  # admission: hold_gap = 1 m
    ],
)
def test_a_loop_on_coordinate_is_the_fleet_engine(name: str, sets: list[str]) -> None:
    sc = load_scenario(name, [*sets, "sim.dt=0.02", "sim.max_step=0.01"])
    setup, config = build_fleet(sc), build_sim(sc)
    fleet = setup.fleet
    traj = simulate_fleet(fleet, setup.q0, setup.s0, config)
    n_rob, dt = setup.q0.shape[0], config.dt
    h = dt / config.substeps
    q, s = setup.q0.copy(), setup.s0.copy()
    order, psi, delta = fleet.slots(s)
    _, joins, slots = start_joins(fleet, s)
    cstate = fleet.controller.init((n_rob,))
    filtered = held = 0
    with np.errstate(all="ignore"):
        for k in range(config.n_steps):
            c = coordinate(fleet, k * dt, q, s, joins=joins, slots=slots, cstate=cstate, dt=dt)
            joins, cstate = c.joins, c.cstate
            psi = joins.psi
            for name_, value in (("v", c.u[:, 0]), ("lambda", c.lam), ("heard", c.heard)):
                np.testing.assert_array_equal(traj.signals[name_][:, k], value, err_msg=name_)
            np.testing.assert_array_equal(traj.signals["x"][:, k], q[:, 0])
            filtered += int(np.sum(c.changed))
            held += int(np.sum(c.held))

            def rhs(
                tau: float, z: FloatArray, u: FloatArray = c.u, psi: FloatArray = psi,
                heard: FloatArray = c.heard, waiting: np.ndarray = c.held,
            ) -> FloatArray:  # fmt: skip
                return np.concatenate(
                    (
                        unicycle_rhs(z[:, :3], u, fleet.disturbance(tau, n_rob)),
                        fleet.reference_rhs(z[:, 3:], order, delta, psi, heard, waiting),
                    ),
                    axis=-1,
                )

            z = np.concatenate((q, s), axis=-1)
            for j in range(config.substeps):
                z = rk4_step(rhs, k * dt + j * h, z, h)
            q = z[:, :3].copy()
            q[:, THETA] = wrap(q[:, THETA])
            s = z[:, 3:]
    # the comparison covered what the coordination does: re-timing, and joining or filtering
    assert np.ptp(traj.signals["lambda"]) > 0
    assert filtered > 0 or np.ptp(traj.signals["heard"]) > 0
    if name == "fleet-50":
        assert held > 0  # the admission case held a robot
