"""The fleet replica: N Section 6 robots in one MuJoCo world, each with its own runtime.

The robots reach the ring and space themselves out; their bodies collide in the
physics (a collision is a MuJoCo contact, counted), which the distance-based
collision metric alone would miss when the declared footprint is too small.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from ringnav.core.errors import ConfigError
from ringnav.drivers.fleet_run import run_fleet
from ringnav.fleet.metrics import fleet_series
from ringnav.plants.diffdrive import DiffDriveParams, mjcf
from ringnav.scenarios.engines import FLEET_REPLICA, engine_for
from ringnav.scenarios.loader import load_scenario

mujoco = pytest.importorskip("mujoco")

from ringnav.plants.mujoco_world import BODIES, GROUND, MujocoWorld, fleet_mjcf  # noqa: E402


def test_the_world_repeats_the_single_robot_model_with_contacts_between_robots() -> None:
    p = DiffDriveParams()
    single = ET.fromstring(mjcf(p))
    world = ET.fromstring(fleet_mjcf(p, 3))
    assert len(world.findall("worldbody/geom")) == 1  # one floor
    bodies = world.findall("worldbody/body")
    assert [b.get("name") for b in bodies] == [f"robot_{i}/base_link" for i in range(3)]
    n_geoms = len(single.findall("worldbody/body//geom"))
    for b in bodies:
        geoms = b.findall(".//geom")
        assert len(geoms) == n_geoms
        for g in geoms:  # every body geom collides with the other robots ...
            assert int(g.get("contype", "1")) & BODIES
            assert int(g.get("conaffinity", "1")) & BODIES
        chassis = next(g for g in geoms if g.get("name", "").endswith("/chassis"))
        assert int(chassis.get("contype", "1")) & GROUND == 0  # ... the chassis not the floor
    assert len(world.findall("actuator/velocity")) == 3 * len(single.findall("actuator/velocity"))
    assert len(world.findall("sensor/*")) == 3 * len(single.findall("sensor/*"))
    with pytest.raises(ConfigError, match=r"fleet\.n: must be >= 1"):
        fleet_mjcf(p, 0)


def _drive(poses: np.ndarray, wheel_speed: float, seconds: float) -> MujocoWorld:
    world = MujocoWorld(DiffDriveParams(), len(poses))
    world.place(poses)
    for i in range(world.n):
        world.plant(i).set_wheel_speeds(wheel_speed, wheel_speed)
    world.step(round(seconds / world.model.opt.timestep))
    return world


def test_two_robots_driving_at_each_other_touch_and_the_touch_is_counted() -> None:
    head_on = np.array([[0.0, 0.0, 0.0], [0.6, 0.0, math.pi]])
    world = _drive(head_on, 8.0, 1.5)
    assert world.contacts >= 1
    assert world.contact_steps > 0
    assert world.take_touched()[0, 1]
    # the contact is physical: neither robot passes through the other
    x0, x1 = world.plant(0).truth().x, world.plant(1).truth().x
    assert x0 < x1
    assert x1 - x0 > 0.1  # axle to axle, at least the two chassis' front overhangs
    # driving apart, they never touch (and the floor is no robot-robot contact)
    apart = _drive(head_on, -8.0, 1.5)
    assert apart.contacts == 0
    assert apart.contact_steps == 0
    assert apart.plant(1).truth().x - apart.plant(0).truth().x > 0.9


def test_each_robot_is_its_own_plant_in_the_shared_world() -> None:
    world = MujocoWorld(DiffDriveParams(), 2)
    world.place(np.array([[0.0, 0.0, 0.0], [0.0, 1.0, 0.0]]))
    world.plant(0).set_wheel_speeds(6.0, 6.0)  # robot 1 stays put
    world.step(500)
    t0, t1 = world.plant(0).truth(), world.plant(1).truth()
    assert t0.x > 0.05
    assert t0.v > 0.1
    assert abs(t1.x) < 1e-3
    assert abs(t1.y - 1.0) < 1e-3
    assert abs(t1.v) < 1e-3
    assert t0.t == t1.t == pytest.approx(0.5)


def test_three_replicas_reach_the_ring_and_space_out() -> None:
    sc = load_scenario("fleet-replica", ["sim.t_final=24"])
    assert engine_for(sc) is FLEET_REPLICA
    res = run_fleet(sc)
    m, traj = res.metrics, res.trajectory
    assert traj.ok
    assert m["n_robots"] == 3
    # spacing: the references reach 120 deg gaps, and the robots follow them to within
    # their tracking and odometry errors (about 2 cm, 2 deg on this ring)
    gap = fleet_series(traj, res.ring)["max_gap_error_deg"]
    assert gap[0] > 30.0
    assert m["final_max_ref_gap_error_deg"] < 0.5
    assert np.max(gap[traj.t > 20.0]) < 3.0
    # no collision by distance, and none in the physics
    assert m["collisions"] == 0
    assert m["body_contacts"] == 0
    assert m["body_contact_time"] == 0.0
    assert m["min_distance"] > 2 * (0.16 + 0.05)
    rho = sc["reference.rho"]
    for i, robot in enumerate(m["robots"]):
        assert abs(robot["final_radius_error"]) < 0.03, i  # on the ring
        assert robot["est_pos_error_final"] < 0.05, i  # its own odometry + gyro estimate
        assert robot["watchdog_stops"] == 0, i
        r_end = np.hypot(traj.signals["x"][i, -1], traj.signals["y"][i, -1])
        assert abs(r_end - rho) < 0.03, i
    # the robots started away from the ring (one inside, two outside)
    r0 = np.hypot(traj.signals["x"][:, 0], traj.signals["y"][:, 0])
    assert np.all(np.abs(r0 - rho) > 0.2)
    # each robot has its own sensors: its own gyro bias, its own noise
    biases = [robot["gyro_bias_estimate"] for robot in m["robots"]]
    assert len(set(biases)) == 3
    # and its own 50 Hz loop
    assert np.allclose(np.diff(traj.t), 0.02)


def test_a_fleet_told_its_robots_are_small_collides_physically() -> None:
    # fleet.radius 5 cm: the target gap of 0.22 rad (15 cm on the ring) looks safe to the
    # distance metric (collisions = 0), but the real chassis are 23 cm long.
    sets = [
        "sim.t_final=10", "fleet.n=2", 'fleet.starts=[[0.69, 0, "-pi/2"], [0.5695, 0.3896, '
        '"0.6 - pi/2"]]', "fleet.spacing=gaps", 'fleet.gaps=[0.22, "2*pi - 0.22"]',
        "fleet.safety=false", "fleet.radius=0.05", "fleet.margin=0", "fleet.gain=0.5",
    ]  # fmt: skip
    res = run_fleet(load_scenario("fleet-replica", sets))
    m = res.metrics
    assert res.trajectory.ok
    assert m["collisions"] == 0
    assert m["body_contacts"] > 0
    assert m["body_contact_time"] > 0.0
    touched = res.trajectory.signals["robots_touched"]
    assert np.array_equal(touched[0], touched[1])  # a contact is between the two
    assert np.nanmax(touched) == 1.0


def test_the_replica_refuses_what_it_does_not_model() -> None:
    with pytest.raises(ConfigError, match=r"disturbance\.kind: .*fleet replica"):
        run_fleet(load_scenario("fleet-replica", ["disturbance.kind=random", "sim.t_final=1"]))
    with pytest.raises(ConfigError, match=r"sim\.max_step: .*fleet replica"):
        run_fleet(load_scenario("fleet-replica", ["sim.max_step=0.005", "sim.t_final=1"]))
