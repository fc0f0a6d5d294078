"""The kinematic plant, the simulated robot and the Robot protocol."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ringnav.core.errors import ConfigError
from ringnav.core.faults import Faults
from ringnav.plants.diffdrive import DiffDriveParams
from ringnav.plants.physical import KinematicPlant
from ringnav.plants.robot import Robot
from ringnav.plants.simulated import SimulatedRobot
from ringnav.sensors.encoders import EncoderParams
from ringnav.sensors.imu import AccelParams, GyroParams


def test_full_circle_returns_to_start() -> None:
    plant = KinematicPlant(DiffDriveParams())
    plant.reset(1.0, 2.0, 0.3)
    # v = r (wl + wr)/2, omega = r (wr - wl)/b; one turn takes 2 pi / omega.
    wl, wr = 4.0, 6.0
    omega = 0.066 * (wr - wl) / 0.2
    plant.set_wheel_speeds(wl, wr)
    n = 2 * math.pi / omega / plant.params.timestep
    plant.step(round(n))
    tr = plant.truth()
    assert tr.omega == pytest.approx(omega)
    assert tr.v == pytest.approx(0.066 * 5.0)
    assert tr.x == pytest.approx(1.0, abs=2e-3)
    assert tr.y == pytest.approx(2.0, abs=2e-3)
    assert tr.theta == pytest.approx(0.3 + 2 * math.pi, abs=1e-3)


def test_kinematic_plant_clips_speed_and_refuses_slip() -> None:
    plant = KinematicPlant(DiffDriveParams(max_wheel_speed=5.0))
    plant.set_wheel_speeds(9.0, -9.0)
    plant.step(1)
    assert (plant.truth().wheel_speed_left, plant.truth().wheel_speed_right) == (5.0, -5.0)
    with pytest.raises(ConfigError, match="mujoco"):
        plant.set_friction_scale(0.5)


def _robot(faults: Faults | None = None, seed: int = 0) -> SimulatedRobot:
    plant = KinematicPlant(DiffDriveParams())
    plant.reset(0.0, 0.0, 0.0)
    return SimulatedRobot(
        plant,
        encoders=EncoderParams(),
        gyro=GyroParams(),
        accel=AccelParams(enabled=True),
        faults=faults or Faults(),
        rng=np.random.default_rng(seed),
    )


def test_simulated_robot_is_a_robot_and_samples_at_its_rates() -> None:
    robot = _robot()
    assert isinstance(robot, Robot)
    robot.read()  # the sample at t = 0
    robot.send(5.0, 5.0)
    robot.wait_until(1.0)
    assert robot.now() == pytest.approx(1.0)
    batch = robot.read()
    assert len(batch.encoders) == 100
    assert len(batch.imu) == 200
    assert robot.read().encoders == ()
    last = batch.encoders[-1]
    assert last.left == math.floor(5.0 * 1.0 * 1320 / (2 * math.pi))
    assert all(math.isfinite(s.accel_x) for s in batch.imu)


def test_same_seed_same_samples() -> None:
    a, b = _robot(seed=3), _robot(seed=3)
    for r in (a, b):
        r.send(3.0, 4.0)
        r.wait_until(0.5)
    assert a.read() == b.read()
    assert a.gyro_bias == b.gyro_bias


def test_latency_dropout_and_blackout() -> None:
    late = _robot(Faults(latency=0.1))
    late.wait_until(0.05)
    assert late.read().encoders == ()
    late.wait_until(0.2)
    assert late.read().encoders[0].t == 0.0

    lossy = _robot(Faults(encoder_dropout=0.5, gyro_dropout=0.5))
    lossy.wait_until(2.0)
    batch = lossy.read()
    assert 60 < len(batch.encoders) < 140
    assert 140 < len(batch.imu) < 260

    dark = _robot(Faults(blackout_start=0.5, blackout_duration=0.5))
    dark.wait_until(1.5)
    times = [s.t for s in dark.read().encoders]
    assert not any(0.5 <= t < 1.0 for t in times)
    assert any(t >= 1.0 for t in times)


def test_dead_zone_and_stall() -> None:
    robot = _robot(Faults(dead_zone=1.0, stall_wheel="right", stall_start=0.2, stall_duration=0.2))
    robot.send(0.5, 0.5)
    robot.wait_until(0.1)
    assert robot.truth().v == 0.0
    robot.send(4.0, 4.0)
    robot.wait_until(0.3)
    assert robot.truth().wheel_speed_right == 0.0
    assert robot.truth().wheel_speed_left == 4.0
    robot.wait_until(0.5)
    assert robot.truth().wheel_speed_right == 4.0


def test_sensor_rate_must_divide_the_physics_step() -> None:
    plant = KinematicPlant(DiffDriveParams(timestep=0.002))
    with pytest.raises(ConfigError, match=r"^gyro_rate: .* steps timestep = 0.002 s"):
        SimulatedRobot(
            plant,
            encoders=EncoderParams(),
            gyro=GyroParams(rate=200.0),
            accel=AccelParams(),
            faults=Faults(),
            rng=np.random.default_rng(0),
        )
