"""Build the robot replica of a scenario (``plant.kind`` kinematic or mujoco) and run it."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from ringnav.faults import Faults
from ringnav.plants.diffdrive import DiffDriveParams
from ringnav.plants.physical import KinematicPlant, Plant
from ringnav.plants.robot import DriveGeometry
from ringnav.plants.simulated import SimulatedRobot
from ringnav.runtime.limits import AxisLimits, DiffDriveLimits
from ringnav.runtime.loop import RuntimeConfig, run_runtime
from ringnav.scenarios.build import build_controller, build_reference, reference_start
from ringnav.scenarios.loader import Scenario
from ringnav.sensors.encoders import EncoderParams
from ringnav.sensors.imu import AccelParams, GyroParams
from ringnav.sim.trajectory import Trajectory

FAULT_KEYS = tuple(Faults.__dataclass_fields__)


def build_params(sc: Scenario) -> DiffDriveParams:
    """The physical parameters of ``[plant]``."""
    return DiffDriveParams(
        geometry=DriveGeometry(
            wheel_separation=sc["plant.wheel_separation"], wheel_radius=sc["plant.wheel_radius"]
        ),
        chassis_mass=sc["plant.chassis_mass"],
        wheel_mass=sc["plant.wheel_mass"],
        max_wheel_speed=sc["plant.max_wheel_speed"],
        max_wheel_torque=sc["plant.max_wheel_torque"],
        servo_gain=sc["plant.servo_gain"],
        friction=sc["plant.friction"],
        timestep=sc["plant.timestep"],
    )


def build_plant(sc: Scenario) -> Plant:
    """The kinematic or MuJoCo plant (MuJoCo imported only here)."""
    params = build_params(sc)
    if sc["plant.kind"] == "mujoco":
        from ringnav.plants.mujoco_robot import MujocoPlant

        return MujocoPlant(params)
    return KinematicPlant(params)


def build_sensors(sc: Scenario) -> tuple[EncoderParams, GyroParams, AccelParams]:
    """The sensor models of ``[sensors]``."""
    return (
        EncoderParams(counts_per_rev=sc["sensors.encoder_cpr"], rate=sc["sensors.encoder_rate"]),
        GyroParams(
            rate=sc["sensors.gyro_rate"],
            noise_density=sc["sensors.gyro_noise_density"],
            bias_sigma=sc["sensors.gyro_bias_sigma"],
        ),
        AccelParams(enabled=sc["sensors.accel"]),
    )


def build_faults(sc: Scenario) -> Faults:
    """The faults of ``[faults]``."""
    return Faults(**{k: sc[f"faults.{k}"] for k in FAULT_KEYS})


def build_runtime_config(sc: Scenario) -> RuntimeConfig:
    """The runtime loop settings of ``[runtime]``, ``[estimator]`` and ``[sim]``."""
    return RuntimeConfig(
        t_final=sc["sim.t_final"],
        dt=sc["sim.dt"],
        limits=DiffDriveLimits(
            linear_x=AxisLimits(
                max_velocity=sc["runtime.linear_x_max_velocity"],
                max_acceleration=sc["runtime.linear_x_max_acceleration"],
                name="runtime.linear_x",
            ),
            angular_z=AxisLimits(
                max_velocity=sc["runtime.angular_z_max_velocity"],
                max_acceleration=sc["runtime.angular_z_max_acceleration"],
                name="runtime.angular_z",
            ),
        ),
        cmd_vel_timeout=sc["runtime.cmd_vel_timeout"],
        calibration_time=sc["estimator.calibration_time"],
        reference_step=sc["runtime.reference_step"],
        hold_reference=sc["runtime.hold_reference"],
        max_gyro_gap=sc["estimator.max_gyro_gap"],
    )


def build_robot(sc: Scenario) -> SimulatedRobot:
    """The simulated robot at the scenario's start pose, seeded from ``sensors.seed``."""
    if sc["sensors.seed"] < 0:
        from ringnav.errors import ConfigError

        raise ConfigError("sensors.seed", f"must be >= 0, got {sc['sensors.seed']}")
    if sc["plant.kind"] != "mujoco" and sc["faults.slip_friction"] != 1.0:
        from ringnav.errors import ConfigError

        raise ConfigError(
            "faults.slip_friction",
            "wheel slip needs plant.kind = 'mujoco' (the kinematic plant has no friction)",
        )
    plant = build_plant(sc)
    plant.reset(sc["robot.x0"], sc["robot.y0"], sc["robot.theta0"])
    enc, gyro, accel = build_sensors(sc)
    return SimulatedRobot(
        plant,
        encoders=enc,
        gyro=gyro,
        accel=accel,
        faults=build_faults(sc),
        rng=np.random.default_rng(sc["sensors.seed"]),
        fault_time_origin=sc["estimator.calibration_time"],
    )


def run_robot(
    sc: Scenario,
    *,
    params: Mapping[str, Any] | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> Trajectory:
    """Run a robot-replica scenario through the runtime loop."""
    config = build_runtime_config(sc)
    robot = build_robot(sc)
    ref = build_reference(sc)
    pose0 = (sc["robot.x0"], sc["robot.y0"], sc["robot.theta0"])
    s0 = reference_start(sc, ref, pose0[:2])
    enc, _, _ = build_sensors(sc)
    return run_runtime(
        robot,
        ref,
        s0,
        build_controller(sc),
        pose0,
        enc,
        config,
        params=params,
        progress=progress,
    )
