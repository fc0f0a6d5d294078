"""Simulated drive trains behind :class:`~ringnav.plants.simulated.SimulatedRobot`.

A :class:`Plant` holds the true state of a simulated robot and advances it by
whole physics steps under wheel-speed setpoints; the sensor models read its
:class:`Truth`. Two plants implement it:

* :class:`KinematicPlant` -- the unicycle (1)-(3) driven through its wheels:
  ``v = r (w_R + w_L) / 2``, ``omega = r (w_R - w_L) / b``, each wheel following
  its setpoint exactly within the speed limit (no dynamics, no slip);
* :class:`~ringnav.plants.mujoco_robot.MujocoPlant` -- the MuJoCo replica.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

from ringnav.plants.diffdrive import DiffDriveParams


@dataclass(frozen=True, slots=True)
class Truth:
    """The true state of a simulated robot at time ``t``.

    ``x, y, theta`` pose (m, m, rad; theta continuous), ``v`` forward speed,
    m/s, ``omega`` yaw rate, rad/s, ``wheel_left/right`` wheel angles, rad
    (cumulative), ``wheel_speed_left/right`` rad/s, ``accel_x, accel_y`` planar
    specific force in the body frame, m/s^2.
    """

    t: float
    x: float
    y: float
    theta: float
    v: float
    omega: float
    wheel_left: float
    wheel_right: float
    wheel_speed_left: float
    wheel_speed_right: float
    accel_x: float
    accel_y: float


class Plant(Protocol):
    """A simulated drive train: true state, wheel-speed setpoints, fixed physics step."""

    @property
    def params(self) -> DiffDriveParams:
        """The physical parameters."""
        ...

    def reset(self, x: float, y: float, theta: float) -> None:
        """Place the robot at rest at a pose, time 0."""
        ...

    def set_wheel_speeds(self, left: float, right: float) -> None:
        """Wheel-speed setpoints, rad/s (clipped to the speed limit)."""
        ...

    def set_friction_scale(self, scale: float) -> None:
        """Multiply the wheel/floor friction (1 = nominal); for slip faults."""
        ...

    def step(self, n: int) -> None:
        """Advance ``n`` physics steps."""
        ...

    def truth(self) -> Truth:
        """The current true state."""
        ...


class KinematicPlant:
    """The unicycle (1)-(3) driven through ideal wheels (exact arc integration).

    Friction does not exist in this model: :meth:`set_friction_scale` is refused
    for anything but 1 (slip needs the MuJoCo plant).
    """

    def __init__(self, params: DiffDriveParams) -> None:
        self._p = params
        self.reset(0.0, 0.0, 0.0)

    @property
    def params(self) -> DiffDriveParams:
        """The physical parameters (geometry, speed limit, time step)."""
        return self._p

    def reset(self, x: float, y: float, theta: float) -> None:
        """Place the robot at rest at a pose, time 0."""
        self._k = 0
        self._q = [x, y, theta]
        self._wheel = [0.0, 0.0]
        self._cmd = [0.0, 0.0]
        self._v = 0.0
        self._omega = 0.0
        self._dv = 0.0

    def set_wheel_speeds(self, left: float, right: float) -> None:
        """Setpoints, clipped to ``params.max_wheel_speed``."""
        lim = self._p.max_wheel_speed
        self._cmd = [min(max(left, -lim), lim), min(max(right, -lim), lim)]

    def set_friction_scale(self, scale: float) -> None:
        """Only 1 is possible: the kinematic model has no friction."""
        if scale != 1.0:
            from ringnav.core.errors import ConfigError

            raise ConfigError(
                "scale",
                f"must be 1, got {scale!r}: the kinematic plant has no friction "
                "(a wheel slip needs the 'mujoco' plant, physics)",
            )

    def step(self, n: int) -> None:
        """Advance ``n`` steps with the wheels at their setpoints (exact arcs)."""
        h = self._p.timestep
        g = self._p.geometry
        wl, wr = self._cmd
        v = 0.5 * g.wheel_radius * (wl + wr)
        omega = g.wheel_radius * (wr - wl) / g.wheel_separation
        self._dv = (v - self._v) / (n * h) if n else 0.0
        self._v, self._omega = v, omega
        x, y, th = self._q
        for _ in range(n):
            dth = omega * h
            # Exact integration of a constant (v, omega) arc over one step.
            c = math.sin(0.5 * dth) / (0.5 * dth) if abs(dth) > 1e-12 else 1.0
            mid = th + 0.5 * dth
            x += v * h * c * math.cos(mid)
            y += v * h * c * math.sin(mid)
            th += dth
        self._q = [x, y, th]
        self._wheel[0] += wl * h * n
        self._wheel[1] += wr * h * n
        self._k += n

    def truth(self) -> Truth:
        """The current true state."""
        x, y, th = self._q
        return Truth(
            t=self._k * self._p.timestep,
            x=x,
            y=y,
            theta=th,
            v=self._v,
            omega=self._omega,
            wheel_left=self._wheel[0],
            wheel_right=self._wheel[1],
            wheel_speed_left=self._cmd[0],
            wheel_speed_right=self._cmd[1],
            accel_x=self._dv,
            accel_y=self._v * self._omega,
        )
