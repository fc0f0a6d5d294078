"""Build the robot replica of a scenario (``plant.kind`` kinematic or mujoco) and run it.

The models name their fields bare; each builder adds the scenario key
(:func:`~ringnav.core.errors.prefixed`), renaming the fields whose key differs
(the encoder's ``counts_per_rev`` is ``sensors.encoder_cpr``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from ringnav.core.errors import ConfigError, prefixed, renamed
from ringnav.core.faults import Faults
from ringnav.core.progress import Progress
from ringnav.estimation.covariance import OdometryNoise, odometry_noise
from ringnav.plants.diffdrive import DiffDriveParams
from ringnav.plants.physical import KinematicPlant, Plant
from ringnav.plants.robot import DriveGeometry
from ringnav.plants.simulated import SimulatedRobot
from ringnav.runtime.limits import AxisLimits, DiffDriveLimits
from ringnav.runtime.loop import RuntimeConfig, run_runtime
from ringnav.scenarios.build import build_controller, build_reference, reference_start
from ringnav.scenarios.config import EstimatorSection, RuntimeSection, SimSection
from ringnav.scenarios.fields import checking, values_of
from ringnav.scenarios.loader import Scenario
from ringnav.sensors.encoders import EncoderParams
from ringnav.sensors.imu import AccelParams, GyroParams
from ringnav.sim.trajectory import Trajectory

#: Scenario keys (in ``[sensors]``) of the sensor models' fields, where they differ.
ENCODER_KEYS = {"counts_per_rev": "encoder_cpr", "rate": "encoder_rate"}
GYRO_KEYS = {
    "rate": "gyro_rate",
    "noise_density": "gyro_noise_density",
    "bias_sigma": "gyro_bias_sigma",
    "full_scale": "gyro_full_scale",
    "resolution": "gyro_resolution",
}
ACCEL_KEYS = {
    "noise_density": "accel_noise_density",
    "full_scale": "accel_full_scale",
    "resolution": "accel_resolution",
}
#: The fields of :class:`DiffDriveParams` that ``[plant]`` sets, by the same name.
PLANT_FIELDS = (
    *("chassis_mass", "wheel_mass", "max_wheel_speed", "max_wheel_torque"),
    *("servo_gain", "friction", "timestep"),
)
#: Scenario keys of :class:`RuntimeConfig`'s fields that are not in ``[runtime]``.
RUNTIME_KEYS = {
    "t_final": "sim.t_final",
    "dt": "sim.dt",
    "calibration_time": "estimator.calibration_time",
    "max_gyro_gap": "estimator.max_gyro_gap",
}


def build_params(sc: Scenario) -> DiffDriveParams:
    """The physical parameters of ``[plant]``."""
    with checking(sc.config.plant) as cfg:
        return DiffDriveParams(
            geometry=DriveGeometry(
                wheel_separation=cfg.wheel_separation, wheel_radius=cfg.wheel_radius
            ),
            **values_of(cfg, PLANT_FIELDS),
        )


def build_plant(sc: Scenario) -> Plant:
    """The kinematic or MuJoCo plant (MuJoCo imported only here)."""
    params = build_params(sc)
    if sc.config.plant.kind == "mujoco":
        from ringnav.plants.mujoco_robot import MujocoPlant

        with renamed({"kind": "plant.kind", "params": "plant"}):
            return MujocoPlant(params)
    return KinematicPlant(params)


def build_sensors(sc: Scenario) -> tuple[EncoderParams, GyroParams, AccelParams]:
    """The sensor models of ``[sensors]``."""
    cfg = sc.config.sensors
    with prefixed("sensors", ENCODER_KEYS):
        encoders = EncoderParams(counts_per_rev=cfg.encoder_cpr, rate=cfg.encoder_rate)
    with prefixed("sensors", GYRO_KEYS):
        gyro = GyroParams(**values_of(cfg, ("rate", "noise_density", "bias_sigma"), prefix="gyro_"))
    with prefixed("sensors", ACCEL_KEYS):
        accel = AccelParams(enabled=cfg.accel)
    return encoders, gyro, accel


def build_odometry_noise(sc: Scenario) -> OdometryNoise:
    """The noise figures of the estimator's covariance (:mod:`ringnav.estimation.covariance`)."""
    encoders, gyro, _ = build_sensors(sc)
    return odometry_noise(
        build_params(sc).geometry, encoders, gyro, sc.config.estimator.calibration_time
    )


def build_faults(sc: Scenario) -> Faults:
    """The faults of ``[faults]``."""
    with checking(sc.config.faults) as cfg:
        return Faults(**cfg.as_kwargs())


def build_runtime_config(sc: Scenario) -> RuntimeConfig:
    """The runtime loop settings of ``[runtime]``, ``[estimator]`` and ``[sim]``."""
    run, est, sim = sc.config.runtime, sc.config.estimator, sc.config.sim
    with prefixed("runtime", RUNTIME_KEYS):
        return _runtime_config(run, est, sim)


def _runtime_config(run: RuntimeSection, est: EstimatorSection, sim: SimSection) -> RuntimeConfig:
    return RuntimeConfig(
        t_final=sim.t_final,
        dt=sim.dt,
        limits=DiffDriveLimits(
            linear_x=AxisLimits(
                max_velocity=run.linear_x_max_velocity,
                max_acceleration=run.linear_x_max_acceleration,
                name="runtime.linear_x",
            ),
            angular_z=AxisLimits(
                max_velocity=run.angular_z_max_velocity,
                max_acceleration=run.angular_z_max_acceleration,
                name="runtime.angular_z",
            ),
        ),
        **values_of(run, ("cmd_vel_timeout", "reference_step", "hold_reference")),
        **values_of(est, ("calibration_time", "max_gyro_gap")),
    )


def build_robot(sc: Scenario) -> SimulatedRobot:
    """The simulated robot at the scenario's start pose, seeded from ``sensors.seed``.

    ``sensors.seed >= 0`` is checked when the scenario is loaded
    (:class:`~ringnav.scenarios.config.SensorsSection`).
    """
    cfg = sc.config
    if cfg.plant.kind != "mujoco" and cfg.faults.slip_friction != 1.0:
        raise ConfigError(
            "faults.slip_friction",
            "wheel slip needs plant.kind = 'mujoco' (the kinematic plant has no friction)",
        )
    plant = build_plant(sc)
    plant.reset(*cfg.robot.pose)
    return simulated_robot(sc, plant, cfg.sensors.seed)


def simulated_robot(sc: Scenario, plant: Plant, seed: int) -> SimulatedRobot:
    """``plant`` with the sensors and faults of ``sc``: its sensor noise seeded by ``seed``,
    its faults timed from the end of the calibration (``estimator.calibration_time``)."""
    enc, gyro, accel = build_sensors(sc)
    with prefixed("sensors", {"timestep": "plant.timestep"}):
        return SimulatedRobot(
            plant,
            encoders=enc,
            gyro=gyro,
            accel=accel,
            faults=build_faults(sc),
            rng=np.random.default_rng(seed),
            fault_time_origin=sc.config.estimator.calibration_time,
        )


def run_robot(
    sc: Scenario,
    *,
    params: Mapping[str, Any] | None = None,
    progress: Progress | None = None,
) -> Trajectory:
    """Run a robot-replica scenario through the runtime loop."""
    config = build_runtime_config(sc)
    robot = build_robot(sc)
    ref = build_reference(sc)
    pose0 = sc.config.robot.pose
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
