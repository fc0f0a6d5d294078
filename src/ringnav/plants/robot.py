"""The robot interface the runtime drives: a simulated plant or a real robot.

The runtime (:mod:`ringnav.runtime`) never sees a physics engine. It talks to a
:class:`Robot`, the same small surface a Jetson-side driver of a real robot
offers: send wheel-speed setpoints, read the sensor samples that arrived, and
let time pass until the next control instant. The kinematic unicycle and the
MuJoCo replica both implement it (through :class:`~ringnav.plants.simulated.SimulatedRobot`);
``docs/ROBOT-INTERFACE.md`` shows a serial-port implementation for hardware.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

from ringnav.core.errors import require_positive


@dataclass(frozen=True, slots=True, kw_only=True)
class DriveGeometry:
    """Nominal geometry of a differential drive, as the runtime and estimator know it.

    Parameters
    ----------
    wheel_separation : float
        Distance between the wheel contact points, m (> 0). The paper's Qrobot: 0.20.
    wheel_radius : float
        m (> 0). The paper's Qrobot: 0.066.
    """

    wheel_separation: float = 0.20
    wheel_radius: float = 0.066

    def __post_init__(self) -> None:
        require_positive("wheel_separation", self.wheel_separation)
        require_positive("wheel_radius", self.wheel_radius)


@dataclass(frozen=True, slots=True)
class EncoderSample:
    """Cumulative encoder counts of both wheels at time ``t`` (s)."""

    t: float
    left: int
    right: int


@dataclass(frozen=True, slots=True)
class ImuSample:
    """An IMU reading at time ``t`` (s): yaw rate ``gyro_z`` (rad/s) and planar
    specific force ``accel_x``, ``accel_y`` (m/s^2, body frame; NaN when the
    accelerometer is off)."""

    t: float
    gyro_z: float
    accel_x: float = float("nan")
    accel_y: float = float("nan")


@dataclass(frozen=True, slots=True)
class SensorBatch:
    """Everything that arrived since the previous :meth:`Robot.read`, oldest first."""

    encoders: tuple[EncoderSample, ...] = ()
    imu: tuple[ImuSample, ...] = ()


@runtime_checkable
class Robot(Protocol):
    """What the runtime needs from a robot (simulated or real).

    Times are seconds on the robot's clock, starting at 0 when the run starts.
    """

    @property
    def geometry(self) -> DriveGeometry:
        """Nominal wheel separation and radius."""
        ...

    def now(self) -> float:
        """The current time, s."""
        ...

    def send(self, left: float, right: float) -> None:
        """Command wheel angular speeds, rad/s (positive drives the robot forward)."""
        ...

    def read(self) -> SensorBatch:
        """The sensor samples delivered since the last call."""
        ...

    def wait_until(self, t: float) -> None:
        """Return at time ``t``: a simulator steps its physics, hardware sleeps."""
        ...
