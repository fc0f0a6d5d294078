"""The MuJoCo replica: model generated from parameters, limits, slip."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ringnav.core.errors import ConfigError
from ringnav.plants.diffdrive import DiffDriveParams, mjcf
from ringnav.plants.robot import DriveGeometry

mujoco = pytest.importorskip("mujoco")

from ringnav.plants.mujoco_robot import MujocoPlant  # noqa: E402


def test_mjcf_compiles_with_the_parameters() -> None:
    p = DiffDriveParams(chassis_mass=2.0, max_wheel_speed=12.0, max_wheel_torque=0.4)
    m = mujoco.MjModel.from_xml_string(mjcf(p))
    assert m.opt.timestep == pytest.approx(1e-3)
    assert float(np.sum(m.body_mass)) == pytest.approx(p.mass)
    assert m.nu == 2
    np.testing.assert_allclose(m.actuator_ctrlrange, [[-12.0, 12.0]] * 2)
    np.testing.assert_allclose(m.actuator_forcerange, [[-0.4, 0.4]] * 2)
    tyre = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "left_tyre")
    assert m.geom_size[tyre][0] == pytest.approx(0.066)


def test_params_are_validated() -> None:
    with pytest.raises(ConfigError, match=r"^timestep: "):
        DiffDriveParams(timestep=0.01)
    with pytest.raises(ConfigError, match=r"^friction: "):
        DiffDriveParams(friction=0.0)
    with pytest.raises(ConfigError, match=r"^caster_radius: "):
        DiffDriveParams(caster_radius=0.1)


def _drive(plant: MujocoPlant, left: float, right: float, seconds: float) -> None:
    plant.set_wheel_speeds(left, right)
    plant.step(round(seconds / plant.params.timestep))


def test_straight_drive_rolls_at_r_omega() -> None:
    plant = MujocoPlant(DiffDriveParams())
    plant.reset(0.5, -0.2, math.pi / 3)
    _drive(plant, 8.0, 8.0, 2.0)
    tr = plant.truth()
    assert tr.v == pytest.approx(0.066 * 8.0, rel=0.03)
    assert abs(tr.omega) < 0.02
    assert tr.theta == pytest.approx(math.pi / 3, abs=0.02)
    # Heading straight along pi/3 from (0.5, -0.2).
    assert math.atan2(tr.y + 0.2, tr.x - 0.5) == pytest.approx(math.pi / 3, abs=0.02)


def test_speed_and_torque_limits_hold() -> None:
    p = DiffDriveParams(max_wheel_speed=10.0, max_wheel_torque=0.3)
    plant = MujocoPlant(p)
    plant.reset(0.0, 0.0, 0.0)
    plant.set_wheel_speeds(50.0, 50.0)
    for _ in range(300):
        plant.step(5)
        assert np.all(np.abs(plant.data.actuator_force) <= 0.3 + 1e-9)
    tr = plant.truth()
    assert tr.wheel_speed_left <= 10.0 + 0.2
    assert tr.wheel_speed_left == pytest.approx(10.0, rel=0.05)


def test_low_friction_makes_the_wheels_slip() -> None:
    plant = MujocoPlant(DiffDriveParams())
    plant.reset(0.0, 0.0, 0.0)
    plant.set_friction_scale(0.02)
    _drive(plant, 15.0, 15.0, 0.5)
    tr = plant.truth()
    rim = 0.066 * 0.5 * (tr.wheel_speed_left + tr.wheel_speed_right)
    assert tr.v < 0.5 * rim  # the wheels spin much faster than the robot moves
    plant.set_friction_scale(1.0)
    assert plant.model.geom_friction[plant._tyres, 0] == pytest.approx(0.9)


def test_turning_in_place_turns_at_the_wheel_rate() -> None:
    plant = MujocoPlant(DiffDriveParams(geometry=DriveGeometry(wheel_separation=0.2)))
    plant.reset(0.0, 0.0, 0.0)
    _drive(plant, -3.0, 3.0, 2.0)
    tr = plant.truth()
    assert tr.omega == pytest.approx(0.066 * 6.0 / 0.2, rel=0.1)
    assert math.hypot(tr.x, tr.y) < 0.01
    assert tr.theta > 2.0  # continuous, not wrapped


def test_imu_channels_at_rest_and_accelerating() -> None:
    plant = MujocoPlant(DiffDriveParams())
    plant.reset(0.0, 0.0, 1.0)
    plant.step(200)
    rest = plant.truth()
    assert abs(rest.accel_x) < 0.05
    assert abs(rest.accel_y) < 0.05
    assert abs(rest.omega) < 1e-3
    plant.set_wheel_speeds(4.0, 4.0)
    v0 = plant.truth().v
    samples = []
    for _ in range(200):
        plant.step(1)
        samples.append(plant.truth().accel_x)
    # The accelerometer's mean forward specific force is the mean acceleration.
    mean_accel = (plant.truth().v - v0) / 0.2
    assert mean_accel > 0.5
    assert float(np.mean(samples)) == pytest.approx(mean_accel, rel=0.2, abs=0.1)


def test_hard_reversal_does_not_tip_the_robot_over() -> None:
    plant = MujocoPlant(DiffDriveParams())
    plant.reset(0.0, 0.0, 0.0)
    _drive(plant, 15.0, 15.0, 1.0)
    worst = 0.0
    plant.set_wheel_speeds(-15.0, -15.0)
    for _ in range(200):
        plant.step(5)
        _w, x, y, _z = plant.data.qpos[3:7]
        worst = max(worst, math.degrees(math.acos(min(1.0, 1.0 - 2.0 * (x * x + y * y)))))
    assert worst < 20.0  # the front skid catches the pitch
    assert plant.truth().v < -0.5  # and it drives backwards afterwards
