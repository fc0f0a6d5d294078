"""ROS 2 message construction for :mod:`ringnav.io.bag` (needs the ``ringnav[ros]`` extra).

Messages come from the ``rosbags`` typestore of ROS 2 Humble; the definitions of
every type used here are the same in later distributions. Covariances are all
zero ("unknown", as the message definitions read it) unless given: the
estimator's odometry carries its noise model's. The IMU reports no orientation
(``orientation_covariance[0] = -1``, as sensor_msgs/Imu prescribes).
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from typing import TYPE_CHECKING, Any

import numpy as np
from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)
from rosbags.typesys import Stores, get_typestore

if TYPE_CHECKING:  # pragma: no cover
    from ringnav.io.options import BagOptions
    from ringnav.references.ring import Ring

#: Joint names of the two driven wheels on ``/joint_states``.
WHEEL_JOINTS = ("left_wheel_joint", "right_wheel_joint")

#: topic -> (message type, signals it needs, latched)
TOPICS: dict[str, tuple[str, tuple[str, ...], bool]] = {
    "/ring": ("nav_msgs/msg/Path", (), True),
    "/odom": ("nav_msgs/msg/Odometry", ("est_x",), False),
    "/tf": ("tf2_msgs/msg/TFMessage", ("est_x",), False),
    "/ground_truth/odom": ("nav_msgs/msg/Odometry", ("x", "gt_vx"), False),
    "/reference/odom": (
        "nav_msgs/msg/Odometry",
        ("x_r", "y_r", "theta_r", "v_r", "omega_r"),
        False,
    ),
    "/cmd_vel": ("geometry_msgs/msg/Twist", ("cmd_v", "cmd_omega"), False),
    "/imu": ("sensor_msgs/msg/Imu", ("imu_wz",), False),
    "/joint_states": (
        "sensor_msgs/msg/JointState",
        ("wheel_speed_left", "wheel_speed_right"),
        False,
    ),
    "/tracking_error": ("geometry_msgs/msg/Vector3Stamped", ("e1", "e2", "e3"), False),
}


def yaw_quaternion(yaw: float) -> tuple[float, float, float, float]:
    """``(x, y, z, w)`` of a rotation by ``yaw`` about +z (REP-103)."""
    return (0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw))


class Messages:
    """Builds and serializes the bag's messages for one set of :class:`BagOptions`."""

    def __init__(self, opts: BagOptions, distro: Stores = Stores.ROS2_HUMBLE) -> None:
        self.opts = opts
        self.store = get_typestore(distro)
        self.T = self.store.types
        self._zeros36 = np.zeros(36)
        self._zeros9 = np.zeros(9)
        self._no_orientation = np.array([-1.0, 0, 0, 0, 0, 0, 0, 0, 0])

    def topics(self, cols: Mapping[str, Any], has_ring: bool) -> Iterator[tuple[str, str, bool]]:
        """``(topic, msgtype, latched)`` of every topic these signals can fill."""
        for topic, (msgtype, needs, latched) in TOPICS.items():
            if topic == "/ring" and not has_ring:
                continue
            if topic == "/cmd_vel" and self.opts.cmd_vel_stamped:
                msgtype = "geometry_msgs/msg/TwistStamped"
            if all(n in cols for n in needs):
                yield topic, msgtype, latched

    @staticmethod
    def latched_qos() -> Qos:
        """Reliable, transient-local, depth 1: late subscribers still get ``/ring``."""
        unset = QosTime(sec=0, nsec=0)
        return Qos(
            history=QosHistory.KEEP_LAST,
            depth=1,
            reliability=QosReliability.RELIABLE,
            durability=QosDurability.TRANSIENT_LOCAL,
            deadline=unset,
            lifespan=unset,
            liveliness=QosLiveliness.AUTOMATIC,
            liveliness_lease_duration=unset,
            avoid_ros_namespace_conventions=False,
        )

    def serialize(self, message: Any) -> Any:
        """CDR bytes of a message."""
        return self.store.serialize_cdr(message, message.__msgtype__)

    def header(self, stamp: int, frame_id: str) -> Any:
        T = self.T
        sec, nanosec = divmod(stamp, 1_000_000_000)
        time = T["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec)
        return T["std_msgs/msg/Header"](stamp=time, frame_id=frame_id)

    def vec(self, x: float, y: float, z: float) -> Any:
        return self.T["geometry_msgs/msg/Vector3"](x=x, y=y, z=z)

    def pose(self, x: float, y: float, yaw: float) -> Any:
        T = self.T
        qx, qy, qz, qw = yaw_quaternion(yaw)
        return T["geometry_msgs/msg/Pose"](
            position=T["geometry_msgs/msg/Point"](x=x, y=y, z=0.0),
            orientation=T["geometry_msgs/msg/Quaternion"](x=qx, y=qy, z=qz, w=qw),
        )

    def twist(self, v: float, omega: float, v_y: float = 0.0) -> Any:
        return self.T["geometry_msgs/msg/Twist"](
            linear=self.vec(v, v_y, 0.0), angular=self.vec(0.0, 0.0, omega)
        )

    def command(self, stamp: int, v: float, omega: float) -> Any:
        """``/cmd_vel``: a Twist, or a TwistStamped in ``base_link`` (diff_drive_controller)."""
        twist = self.twist(v, omega)
        if not self.opts.cmd_vel_stamped:
            return twist
        return self.T["geometry_msgs/msg/TwistStamped"](
            header=self.header(stamp, self.opts.base_frame), twist=twist
        )

    def odometry(
        self,
        stamp: int,
        child: str,
        x: float,
        y: float,
        yaw: float,
        v_x: float,
        v_y: float,
        omega: float,
        *,
        covariance: tuple[Any, Any] | None = None,
    ) -> Any:
        """Pose in ``odom``, twist in the child frame (nav_msgs/Odometry's convention);
        ``covariance`` is the (pose, twist) pair of row-major 6x6, zero when None."""
        T = self.T
        pose_cov, twist_cov = (
            (self._zeros36, self._zeros36)
            if covariance is None
            else tuple(np.asarray(c, dtype=np.float64) for c in covariance)
        )
        return T["nav_msgs/msg/Odometry"](
            header=self.header(stamp, self.opts.odom_frame),
            child_frame_id=child,
            pose=T["geometry_msgs/msg/PoseWithCovariance"](
                pose=self.pose(x, y, yaw), covariance=pose_cov
            ),
            twist=T["geometry_msgs/msg/TwistWithCovariance"](
                twist=self.twist(v_x, omega, v_y), covariance=twist_cov
            ),
        )

    def transform(self, stamp: int, x: float, y: float, yaw: float) -> Any:
        """``odom -> base_link`` on ``/tf``, as a robot's odometry node broadcasts it."""
        T = self.T
        qx, qy, qz, qw = yaw_quaternion(yaw)
        tf = T["geometry_msgs/msg/TransformStamped"](
            header=self.header(stamp, self.opts.odom_frame),
            child_frame_id=self.opts.base_frame,
            transform=T["geometry_msgs/msg/Transform"](
                translation=self.vec(x, y, 0.0),
                rotation=T["geometry_msgs/msg/Quaternion"](x=qx, y=qy, z=qz, w=qw),
            ),
        )
        return T["tf2_msgs/msg/TFMessage"](transforms=[tf])

    def imu(
        self,
        stamp: int,
        omega_z: float,
        a_x: float,
        a_y: float,
        a_z: float,
        *,
        gyro_variance: float = 0.0,
    ) -> Any:
        """A yaw-rate IMU; a non-finite acceleration is reported as absent
        (``linear_acceleration_covariance[0] = -1``), as for the orientation."""
        accel = all(math.isfinite(a) for a in (a_x, a_y, a_z))
        gyro_cov = self._zeros9.copy()
        gyro_cov[8] = gyro_variance
        return self.T["sensor_msgs/msg/Imu"](
            header=self.header(stamp, self.opts.base_frame),
            orientation=self.T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
            orientation_covariance=self._no_orientation,
            angular_velocity=self.vec(0.0, 0.0, omega_z),
            angular_velocity_covariance=gyro_cov,
            linear_acceleration=self.vec(a_x, a_y, a_z) if accel else self.vec(0.0, 0.0, 0.0),
            linear_acceleration_covariance=self._zeros9 if accel else self._no_orientation,
        )

    def joint_state(
        self, stamp: int, position: tuple[float, float], velocity: tuple[float, float]
    ) -> Any:
        """Wheel angles (rad) and speeds (rad/s), left then right."""
        return self.T["sensor_msgs/msg/JointState"](
            header=self.header(stamp, self.opts.base_frame),
            name=list(WHEEL_JOINTS),
            position=np.array(position, dtype=np.float64),
            velocity=np.array(velocity, dtype=np.float64),
            effort=np.zeros(0),
        )

    def vector3(self, stamp: int, x: float, y: float, z: float) -> Any:
        return self.T["geometry_msgs/msg/Vector3Stamped"](
            header=self.header(stamp, self.opts.base_frame), vector=self.vec(x, y, z)
        )

    def ring_path(self, ring: Ring, stamp: int) -> Any:
        """The ring as a closed path of poses tangent to it, in the direction of circulation."""
        T = self.T
        cx, cy, rho = ring.cx, ring.cy, ring.rho
        n = self.opts.ring_points
        sign = -ring.sign  # the polar angle decreases clockwise
        poses = []
        for k in range(n + 1):
            a = sign * 2.0 * math.pi * k / n
            p = self.pose(cx + rho * math.cos(a), cy + rho * math.sin(a), a + sign * math.pi / 2)
            header = self.header(stamp, self.opts.odom_frame)
            poses.append(T["geometry_msgs/msg/PoseStamped"](header=header, pose=p))
        return T["nav_msgs/msg/Path"](header=self.header(stamp, self.opts.odom_frame), poses=poses)
