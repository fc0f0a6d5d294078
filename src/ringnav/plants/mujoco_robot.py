"""The MuJoCo replica of the paper's robot (optional extra ``ringnav[physics]``).

``mujoco`` is imported when a :class:`MujocoPlant` is made, never at package
import. The model comes from :func:`ringnav.plants.diffdrive.mjcf`.
"""

from __future__ import annotations

import math

from ringnav.core.angles import TWO_PI
from ringnav.core.errors import ConfigError, require_extra
from ringnav.plants.diffdrive import DiffDriveParams, mjcf
from ringnav.plants.physical import Truth


class MujocoPlant:
    """Rigid-body differential drive on a floor, stepped by MuJoCo.

    Wheel-speed setpoints go to the two velocity actuators (clipped by their
    ``ctrlrange``, torque-limited by their ``forcerange``); the true pose is
    read from the free joint, the wheel angles from the hinge joints, yaw rate
    and specific force from the model's gyro and accelerometer at the axle.
    """

    def __init__(self, params: DiffDriveParams) -> None:
        mj = require_extra("mujoco", "physics", field="kind")
        self._mj = mj
        self._p = params
        try:
            self.model = mj.MjModel.from_xml_string(mjcf(params))
        except ValueError as exc:  # e.g. masses or inertias below MuJoCo's minimum
            message = str(exc).removeprefix("Error: ").splitlines()[0]
            raise ConfigError("params", f"MuJoCo refuses the model: {message}") from None
        self.data = mj.MjData(self.model)
        m = self.model
        self._tyres = [
            mj.mj_name2id(m, mj.mjtObj.mjOBJ_GEOM, n) for n in ("left_tyre", "right_tyre")
        ]
        self._friction0 = m.geom_friction[self._tyres, 0].copy()
        joint = mj.mjtObj.mjOBJ_JOINT
        sensor = mj.mjtObj.mjOBJ_SENSOR
        self._jl = int(m.jnt_qposadr[mj.mj_name2id(m, joint, "left")])
        self._jr = int(m.jnt_qposadr[mj.mj_name2id(m, joint, "right")])
        self._vl = int(m.jnt_dofadr[mj.mj_name2id(m, joint, "left")])
        self._vr = int(m.jnt_dofadr[mj.mj_name2id(m, joint, "right")])
        self._gyro = int(m.sensor_adr[mj.mj_name2id(m, sensor, "gyro")])
        self._acc = int(m.sensor_adr[mj.mj_name2id(m, sensor, "accel")])
        self._theta = 0.0

    @property
    def params(self) -> DiffDriveParams:
        """The physical parameters the model was generated from."""
        return self._p

    def reset(self, x: float, y: float, theta: float) -> None:
        """Place the robot at rest at a pose (wheels on the floor), time 0."""
        mj, d = self._mj, self.data
        mj.mj_resetData(self.model, d)
        d.qpos[0:3] = (x, y, self._p.geometry.wheel_radius)
        d.qpos[3:7] = (math.cos(0.5 * theta), 0.0, 0.0, math.sin(0.5 * theta))
        self.set_friction_scale(1.0)
        mj.mj_forward(self.model, d)
        self._theta = theta

    def set_wheel_speeds(self, left: float, right: float) -> None:
        """Actuator setpoints, rad/s."""
        self.data.ctrl[0] = left
        self.data.ctrl[1] = right

    def set_friction_scale(self, scale: float) -> None:
        """Scale the tyres' sliding friction (a wet or dusty patch)."""
        if not scale > 0:
            raise ConfigError("scale", f"must be > 0, got {scale!r}")
        self.model.geom_friction[self._tyres, 0] = self._friction0 * scale

    def step(self, n: int) -> None:
        """Advance ``n`` physics steps (tracking the continuous heading every 50 steps)."""
        while n > 0:
            k = min(n, 50)
            self._mj.mj_step(self.model, self.data, nstep=k)
            n -= k
            self._track_yaw()

    def _track_yaw(self) -> float:
        w, qx, qy, qz = self.data.qpos[3:7].tolist()
        yaw = math.atan2(2.0 * (w * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
        # Continuous heading: the turn count nearest the previous value.
        yaw += TWO_PI * round((self._theta - yaw) / TWO_PI)
        self._theta = yaw
        return yaw

    def truth(self) -> Truth:
        """The true state from MuJoCo's ``qpos``, ``qvel`` and sensors."""
        d = self.data
        qpos = d.qpos.tolist()
        qvel = d.qvel.tolist()
        sd = d.sensordata.tolist()
        yaw = self._theta
        c, s = math.cos(yaw), math.sin(yaw)
        return Truth(
            t=float(d.time),
            x=qpos[0],
            y=qpos[1],
            theta=yaw,
            v=c * qvel[0] + s * qvel[1],
            omega=sd[self._gyro + 2],
            wheel_left=qpos[self._jl],
            wheel_right=qpos[self._jr],
            wheel_speed_left=qvel[self._vl],
            wheel_speed_right=qvel[self._vr],
            accel_x=sd[self._acc],
            accel_y=sd[self._acc + 1],
        )
