"""The sections of the robot replica of Section 6 (docs/ROBOT-INTERFACE.md).

``[plant]``, ``[sensors]``, ``[estimator]``, ``[runtime]`` and ``[faults]``: a
plant other than ``ideal`` runs the runtime loop (sensors -> estimator -> law ->
wheels). The models they build (``DiffDriveParams``, the sensor models,
``RuntimeConfig``, ``Faults``) check the ranges.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any, ClassVar, Literal, get_args

from ringnav.core.errors import require_nonnegative
from ringnav.core.faults import WHEELS, Wheel
from ringnav.scenarios.fields import setting

#: The plants a scenario runs on: the ideal unicycle, or the robot replica on the
#: kinematic or the MuJoCo plant (each an engine of ``scenarios.engines``).
PlantKind = Literal["ideal", "kinematic", "mujoco"]
PLANT_KINDS: tuple[PlantKind, ...] = get_args(PlantKind)


@dataclass(frozen=True, slots=True, kw_only=True)
class PlantSection:
    """``[plant]``: which plant, and the replica's physical parameters.

    A plant other than ``ideal`` runs the runtime loop (sensors -> estimator ->
    law -> wheels); the parameters are checked by ``DiffDriveParams``.
    """

    SECTION: ClassVar[str] = "plant"

    kind: PlantKind = setting(
        "choice",
        "ideal",
        "ideal: exact state feedback on (1)-(3); kinematic: unicycle through wheels, "
        "sensors and estimator; mujoco: physics replica (extra ringnav[physics])",
        PLANT_KINDS,
    )
    timestep: float = setting("number", 1e-3, "physics step, s (1e-4 .. 5e-3)")
    wheel_separation: float = setting("number", 0.20, "wheelbase (track width), m (> 0)")
    wheel_radius: float = setting("number", 0.066, "wheel radius, m (> 0)")
    chassis_mass: float = setting("number", 1.4, "chassis mass, kg (> 0)")
    wheel_mass: float = setting("number", 0.06, "mass of each wheel, kg (> 0)")
    max_wheel_speed: float = setting("number", 15.0, "motor speed limit, rad/s (> 0)")
    max_wheel_torque: float = setting("number", 0.6, "motor torque limit, N m (> 0)")
    servo_gain: float = setting("number", 0.3, "wheel speed servo gain, N m s/rad (> 0)")
    friction: float = setting("number", 0.9, "wheel/floor sliding friction (> 0)")


@dataclass(frozen=True, slots=True, kw_only=True)
class SensorsSection:
    """``[sensors]``: encoders and IMU (rates and noise checked by the sensor models)."""

    SECTION: ClassVar[str] = "sensors"

    seed: int = setting("int", 0, "seed of the sensor noise, bias and dropouts (>= 0)")
    encoder_cpr: int = setting("int", 1320, "encoder counts per wheel revolution (> 0)")
    encoder_rate: float = setting("number", 100.0, "encoder sample rate, Hz (> 0)")
    gyro_rate: float = setting("number", 200.0, "gyro sample rate, Hz (> 0)")
    gyro_noise_density: float = setting(
        "number", 0.005 * math.pi / 180, "gyro noise density, rad/s/sqrt(Hz) (>= 0)"
    )
    gyro_bias_sigma: float = setting("number", math.pi / 180, "per-run gyro bias std, rad/s (>= 0)")
    accel: bool = setting("bool", False, "also sample the accelerometer (recorded, not used)")

    def __post_init__(self) -> None:
        require_nonnegative("seed", self.seed)


@dataclass(frozen=True, slots=True, kw_only=True)
class EstimatorSection:
    """``[estimator]``: wheel odometry fused with the gyro."""

    SECTION: ClassVar[str] = "estimator"

    calibration_time: float = setting("number", 1.0, "gyro bias calibration at rest, s (>= 0)")
    max_gyro_gap: float = setting("number", 0.05, "longer gyro gaps are bridged by the encoders, s")


@dataclass(frozen=True, slots=True, kw_only=True)
class RuntimeSection:
    """``[runtime]``: the fixed-rate loop on the robot (checked by ``RuntimeConfig``)."""

    SECTION: ClassVar[str] = "runtime"

    linear_x_max_velocity: float = setting("number", 1.0, "diff_drive linear.x.max_velocity, m/s")
    linear_x_max_acceleration: float = setting(
        "number", 2.0, "diff_drive linear.x.max_acceleration, m/s^2"
    )
    angular_z_max_velocity: float = setting(
        "number", 4.0, "diff_drive angular.z.max_velocity, rad/s"
    )
    angular_z_max_acceleration: float = setting(
        "number", 8.0, "diff_drive angular.z.max_acceleration, rad/s^2"
    )
    cmd_vel_timeout: float = setting("number", 0.5, "watchdog: largest estimate age, s (> 0)")
    reference_step: float = setting("number", 0.02, "largest RK4 step of the reference, s (> 0)")
    hold_reference: bool = setting("bool", False, "freeze the reference while the watchdog stops")


@dataclass(frozen=True, slots=True, kw_only=True)
class FaultsSection:
    """``[faults]``: what goes wrong on the replica (checked by ``Faults``)."""

    SECTION: ClassVar[str] = "faults"

    encoder_dropout: float = setting("number", 0.0, "probability an encoder sample is lost [0, 1)")
    gyro_dropout: float = setting("number", 0.0, "probability a gyro sample is lost [0, 1)")
    latency: float = setting("number", 0.0, "measurement delivery delay, s (>= 0)")
    gyro_bias_drift: float = setting("number", 0.0, "gyro bias drift after calibration, rad/s^2")
    dead_zone: float = setting("number", 0.0, "motor dead zone on wheel setpoints, rad/s (>= 0)")
    slip_friction: float = setting("number", 1.0, "friction factor in the slip window (> 0)")
    slip_start: float = setting("number", 0.0, "slip window start, s")
    slip_duration: float = setting("number", 0.0, "slip window length, s (0: none)")
    stall_wheel: Wheel = setting("choice", "none", "wheel held at zero", WHEELS)
    stall_start: float = setting("number", 0.0, "stall window start, s")
    stall_duration: float = setting("number", 0.0, "stall window length, s (0: none)")
    blackout_start: float = setting("number", 0.0, "all-sensor blackout start, s")
    blackout_duration: float = setting("number", 0.0, "all-sensor blackout length, s (0: none)")

    def as_kwargs(self) -> dict[str, Any]:
        """The fields by name, as ``Faults(**...)`` takes them."""
        return {f.name: getattr(self, f.name) for f in fields(self)}
