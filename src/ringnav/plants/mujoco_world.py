"""Several replicas of the paper's robot in one MuJoCo world (optional extra ``ringnav[physics]``).

:func:`fleet_mjcf` generates the world from the single robot's model
(:func:`ringnav.plants.diffdrive.mjcf`), not from a second copy of it: the
robot's ``base_link`` body, its actuators and its sensors are repeated ``n``
times with every name prefixed ``robot_<i>/``, over **one** floor (N floors
would give each wheel N ground contacts). Contacts between robots are switched
on: in the single robot's model the chassis box is a visual and inertial body
only (``contype = conaffinity = 0``); here it collides with the other robots'
chassis, tyres, caster and skid (collision bit 2), never with the floor (bit 1),
so ground contacts are those of the single robot, once each. MuJoCo already
excludes contacts within a robot (a body with itself and with its parent).

:class:`MujocoWorld` steps the world; :meth:`MujocoWorld.plant` gives robot
``i`` as a :class:`~ringnav.plants.physical.Plant` (set its wheel speeds, read
its truth), so each robot keeps its own sensors
(:class:`~ringnav.plants.simulated.SimulatedRobot`). A **physical collision**
is a MuJoCo contact between geoms of two different robots: the world checks
them after every block of physics steps it is asked for (the sensors' tick,
5 ms by default) and counts each pair's contact onsets.
"""

from __future__ import annotations

import copy
import math
import xml.etree.ElementTree as ET

import numpy as np

from ringnav.core.angles import TWO_PI
from ringnav.core.errors import ConfigError, require_extra
from ringnav.plants.diffdrive import DiffDriveParams, mjcf
from ringnav.plants.physical import Truth

#: Collision bits: the floor and the wheels' ground contacts (1), robot against robot (2).
GROUND, BODIES = 1, 2


def robot_prefix(i: int) -> str:
    """The name prefix of robot ``i`` in the world: ``robot_<i>/``."""
    return f"robot_{i}/"


def fleet_mjcf(params: DiffDriveParams, n: int) -> str:
    """The MJCF of ``n`` copies of the robot of :func:`~ringnav.plants.diffdrive.mjcf` on one floor.

    Every name of robot ``i`` (bodies, joints, geoms, sites, actuators, sensors
    and their references) is prefixed ``robot_<i>/``. The chassis gets collision
    bit 2 only; the tyres, caster and skid keep their ground contacts and also
    collide with bit 2. Placing the robots is :meth:`MujocoWorld.place`'s job.
    """
    if n < 1:
        raise ConfigError("fleet.n", f"must be >= 1, got {n}")
    single = ET.fromstring(mjcf(params))
    world = copy.deepcopy(single)
    world.set("model", f"qrobot_fleet_{n}")
    body = single.find("worldbody/body")
    actuators = single.find("actuator")
    sensors = single.find("sensor")
    assert body is not None
    assert actuators is not None
    assert sensors is not None
    worldbody, wact, wsens = world.find("worldbody"), world.find("actuator"), world.find("sensor")
    assert worldbody is not None
    assert wact is not None
    assert wsens is not None
    for parent in (worldbody, wact, wsens):
        for child in list(parent):
            if child.tag != "geom":  # keep the one floor
                parent.remove(child)
    floor = worldbody.find("geom")
    assert floor is not None
    floor.set("contype", str(GROUND))
    floor.set("conaffinity", str(GROUND))
    for i in range(n):
        pre = robot_prefix(i)
        worldbody.append(_robot_body(body, pre))
        for src, dst in ((actuators, wact), (sensors, wsens)):
            for el in src:
                dst.append(_prefixed(el, pre, ("name", "joint", "site")))
    return ET.tostring(world, encoding="unicode")


def _prefixed(el: ET.Element, pre: str, attrs: tuple[str, ...]) -> ET.Element:
    """A copy of ``el`` whose attributes ``attrs`` (those it has) start with ``pre``."""
    e = copy.deepcopy(el)
    for attr in attrs:
        if attr in e.attrib:
            e.set(attr, pre + e.get(attr, ""))
    return e


def _robot_body(body: ET.Element, pre: str) -> ET.Element:
    """A copy of the robot's body, every name prefixed ``pre``: the chassis collides with
    the other robots only, the other geoms with the ground and the robots."""
    b = copy.deepcopy(body)
    for el in b.iter():
        if "name" in el.attrib:
            el.set("name", pre + el.get("name", ""))
        if el.tag == "geom":
            bits = BODIES if el.get("contype") == "0" else GROUND | BODIES  # "0": the chassis
            el.set("contype", str(bits))
            el.set("conaffinity", str(bits))
    return b


class MujocoWorld:
    """``n`` robot replicas in one MuJoCo world, stepped together.

    Parameters
    ----------
    params : DiffDriveParams
        Every robot's physical parameters (one model, repeated).
    n : int
        Number of robots (>= 1).
    """

    def __init__(self, params: DiffDriveParams, n: int) -> None:
        mj = require_extra("mujoco", "physics", field="plant.kind")
        self._mj = mj
        self.params = params
        self.n = n
        try:
            self.model = mj.MjModel.from_xml_string(fleet_mjcf(params, n))
        except ValueError as exc:  # e.g. masses or inertias below MuJoCo's minimum
            message = str(exc).removeprefix("Error: ").splitlines()[0]
            raise ConfigError("plant", f"MuJoCo refuses the model: {message}") from None
        self.data = mj.MjData(self.model)
        m = self.model
        #: The robot each geom belongs to (-1: the floor).
        self.geom_robot = np.full(m.ngeom, -1, dtype=np.int64)
        for g in range(m.ngeom):
            name = mj.mj_id2name(m, mj.mjtObj.mjOBJ_GEOM, g) or ""
            if name.startswith("robot_"):
                self.geom_robot[g] = int(name[len("robot_") : name.index("/")])
        self._plants = [WorldPlant(self, i) for i in range(n)]
        self._touching = np.zeros((n, n), dtype=bool)
        #: Contact onsets of each pair ``(i < j)`` so far.
        self.onsets = np.zeros((n, n), dtype=np.int64)
        #: Pairs that touched since :meth:`take_touched` was last called.
        self._touched = np.zeros((n, n), dtype=bool)
        #: Physics steps with at least one robot-robot contact (at the checks).
        self.contact_steps = 0
        self.steps = 0

    def plant(self, i: int) -> WorldPlant:
        """Robot ``i`` as a :class:`~ringnav.plants.physical.Plant`."""
        return self._plants[i]

    def place(self, poses: np.ndarray) -> None:
        """Reset the world and put the robots at rest at ``poses`` ``(n, 3)``, time 0."""
        self._mj.mj_resetData(self.model, self.data)
        for plant, pose in zip(self._plants, poses, strict=True):
            plant.set_pose(float(pose[0]), float(pose[1]), float(pose[2]))
        self._mj.mj_forward(self.model, self.data)
        self._touching[:] = False
        self._touched[:] = False
        self.onsets[:] = 0
        self.contact_steps = self.steps = 0

    def step(self, n: int) -> None:
        """Advance ``n`` physics steps, then check the robot-robot contacts."""
        while n > 0:
            k = min(n, 50)
            self._mj.mj_step(self.model, self.data, nstep=k)
            n -= k
            self.steps += k
            for p in self._plants:
                p.track_yaw()
            self._check_contacts(k)

    def touching(self) -> np.ndarray:
        """``(n, n)`` symmetric: which robots touch at the last check."""
        return self._touching.copy()

    def take_touched(self) -> np.ndarray:
        """``(n, n)``: which robots touched at any check since the previous call."""
        out = self._touched.copy()
        self._touched[:] = False
        return out

    @property
    def contacts(self) -> int:
        """Contact onsets over every pair so far (a pair touching twice counts twice)."""
        return int(np.sum(np.triu(self.onsets, 1)))

    def _check_contacts(self, k: int) -> None:
        d, n = self.data, self.n
        now = np.zeros((n, n), dtype=bool)
        if d.ncon:
            geoms = d.contact.geom[: d.ncon]
            ri, rj = self.geom_robot[geoms[:, 0]], self.geom_robot[geoms[:, 1]]
            between = (ri >= 0) & (rj >= 0) & (ri != rj)
            now[ri[between], rj[between]] = True
            now |= now.T
        self.onsets += now & ~self._touching
        self._touching = now
        self._touched |= now
        if now.any():
            self.contact_steps += k


class WorldPlant:
    """Robot ``i`` of a :class:`MujocoWorld`, as a :class:`~ringnav.plants.physical.Plant`.

    Its :meth:`step` steps the whole world: with several robots, step the world
    once for all of them (:func:`~ringnav.plants.simulated.step_together`).
    """

    def __init__(self, world: MujocoWorld, i: int) -> None:
        mj, m = world._mj, world.model
        self._world, self._mj, self.index = world, mj, i
        pre = robot_prefix(i)
        joint, sensor = mj.mjtObj.mjOBJ_JOINT, mj.mjtObj.mjOBJ_SENSOR
        root = mj.mj_name2id(m, joint, pre + "root")
        self._q0 = int(m.jnt_qposadr[root])
        self._v0 = int(m.jnt_dofadr[root])
        self._jl = int(m.jnt_qposadr[mj.mj_name2id(m, joint, pre + "left")])
        self._jr = int(m.jnt_qposadr[mj.mj_name2id(m, joint, pre + "right")])
        self._vl = int(m.jnt_dofadr[mj.mj_name2id(m, joint, pre + "left")])
        self._vr = int(m.jnt_dofadr[mj.mj_name2id(m, joint, pre + "right")])
        self._gyro = int(m.sensor_adr[mj.mj_name2id(m, sensor, pre + "gyro")])
        self._acc = int(m.sensor_adr[mj.mj_name2id(m, sensor, pre + "accel")])
        act = mj.mjtObj.mjOBJ_ACTUATOR
        self._cl = mj.mj_name2id(m, act, pre + "left_motor")
        self._cr = mj.mj_name2id(m, act, pre + "right_motor")
        self._tyres = [
            mj.mj_name2id(m, mj.mjtObj.mjOBJ_GEOM, pre + n) for n in ("left_tyre", "right_tyre")
        ]
        self._friction0 = m.geom_friction[self._tyres, 0].copy()
        self._theta = 0.0

    @property
    def params(self) -> DiffDriveParams:
        """The physical parameters (every robot's)."""
        return self._world.params

    def set_pose(self, x: float, y: float, theta: float) -> None:
        """Put the robot at rest at a pose (wheels on the floor), without a forward pass."""
        d, q0, v0 = self._world.data, self._q0, self._v0
        d.qpos[q0 : q0 + 3] = (x, y, self.params.geometry.wheel_radius)
        d.qpos[q0 + 3 : q0 + 7] = (math.cos(0.5 * theta), 0.0, 0.0, math.sin(0.5 * theta))
        d.qvel[v0 : v0 + 6] = 0.0
        d.qpos[self._jl] = d.qpos[self._jr] = 0.0
        d.qvel[self._vl] = d.qvel[self._vr] = 0.0
        d.ctrl[self._cl] = d.ctrl[self._cr] = 0.0
        self.set_friction_scale(1.0)
        self._theta = theta

    def reset(self, x: float, y: float, theta: float) -> None:
        """Place this robot at rest at a pose (the others stay where they are)."""
        self.set_pose(x, y, theta)
        self._mj.mj_forward(self._world.model, self._world.data)

    def set_wheel_speeds(self, left: float, right: float) -> None:
        """Actuator setpoints, rad/s."""
        d = self._world.data
        d.ctrl[self._cl] = left
        d.ctrl[self._cr] = right

    def set_friction_scale(self, scale: float) -> None:
        """Scale this robot's tyres' sliding friction."""
        if not scale > 0:
            raise ConfigError("faults.slip_friction", f"must be > 0, got {scale!r}")
        self._world.model.geom_friction[self._tyres, 0] = self._friction0 * scale

    def step(self, n: int) -> None:
        """Advance the whole world ``n`` physics steps."""
        self._world.step(n)

    def track_yaw(self) -> None:
        """Keep the continuous heading (the turn count nearest the previous value)."""
        q0 = self._q0
        w, qx, qy, qz = self._world.data.qpos[q0 + 3 : q0 + 7].tolist()
        yaw = math.atan2(2.0 * (w * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
        yaw += TWO_PI * round((self._theta - yaw) / TWO_PI)
        self._theta = yaw

    def truth(self) -> Truth:
        """This robot's true state from the world's ``qpos``, ``qvel`` and sensors."""
        d = self._world.data
        q0, v0 = self._q0, self._v0
        yaw = self._theta
        c, s = math.cos(yaw), math.sin(yaw)
        vx, vy = float(d.qvel[v0]), float(d.qvel[v0 + 1])
        return Truth(
            t=float(d.time),
            x=float(d.qpos[q0]),
            y=float(d.qpos[q0 + 1]),
            theta=yaw,
            v=c * vx + s * vy,
            omega=float(d.sensordata[self._gyro + 2]),
            wheel_left=float(d.qpos[self._jl]),
            wheel_right=float(d.qpos[self._jr]),
            wheel_speed_left=float(d.qvel[self._vl]),
            wheel_speed_right=float(d.qvel[self._vr]),
            accel_x=float(d.sensordata[self._acc]),
            accel_y=float(d.sensordata[self._acc + 1]),
        )
