"""What comes in from the wire is checked before it acts.

A controller for a real robot must not turn a broken driver's message into a
command. Every ``nav_msgs/Odometry`` and ``sensor_msgs/Imu`` the node receives,
and every ``/cmd_vel`` the simulated robot receives, passes one of the checks
below first. A message that fails is **dropped**: it never becomes the pose, the
command or the watchdog's notion of fresh data. Each drop is counted by kind
(:class:`InputCounts`, in ``/diagnostics`` as ``ringnav: inputs``) and reported
once per kind and topic in one line.

The kinds:

``non-finite``
    a NaN or infinite number in a field that is used (position, orientation,
    twist, angular velocity, an acceleration that is not marked absent, a
    command), or one whose magnitude reaches :data:`MAGNITUDE_BOUND`;
``quaternion``
    an orientation whose squared norm is more than :data:`QUATERNION_TOLERANCE`
    from 1 (the all-zero quaternion of an unset message among them);
``covariance``
    a 6x6 (or 3x3) covariance that is not symmetric positive semi-definite
    (to :data:`COVARIANCE_TOLERANCE` relative to its largest entry), or not
    finite; the ``-1`` in element 0 that marks an absent ``sensor_msgs/Imu``
    field is the one exception, as the message defines;
``frame``
    ``header.frame_id`` or ``child_frame_id`` other than the ones the node was
    given (``--odom-frame``, ``--base-frame``); a command's frame must be the
    base frame or empty;
``stamp``
    an odometry ``header.stamp`` that is zero (unset: it says nothing about the
    data's age) or has ``nanosec`` outside ``[0, 1e9)``.

Freshness (:class:`Freshness`) is a rule on the receive time and the stamp
together; see its docstring and docs/ROS2.md.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

#: Largest squared-norm error ``| |q|^2 - 1 |`` of an orientation accepted as a unit quaternion.
QUATERNION_TOLERANCE = 1e-3
#: Relative tolerance of the symmetry and positive semi-definiteness of a covariance.
COVARIANCE_TOLERANCE = 1e-9
#: Any used number at or beyond this magnitude counts as non-finite (m, rad, m/s, rad/s):
#: the same bound the engines' accuracy contract puts on states and inputs.
MAGNITUDE_BOUND = 1e6
#: Kinds of dropped messages, in the order the diagnostics list them.
KINDS = ("non-finite", "quaternion", "covariance", "frame", "stamp")


def _finite(values: Iterable[float]) -> bool:
    return all(math.isfinite(v) and abs(v) < MAGNITUDE_BOUND for v in values)


def _unit(q: Any) -> bool:
    n2 = q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w
    return abs(n2 - 1.0) <= QUATERNION_TOLERANCE


def _psd(values: Any, n: int) -> bool:
    c = np.asarray(values, dtype=np.float64)
    if c.size != n * n or not np.all(np.isfinite(c)):
        return False
    c = c.reshape(n, n)
    scale = max(1.0, float(np.max(np.abs(c))))
    if np.max(np.abs(c - c.T)) > COVARIANCE_TOLERANCE * scale:
        return False
    return bool(np.min(np.linalg.eigvalsh(0.5 * (c + c.T))) >= -COVARIANCE_TOLERANCE * scale)


def stamp_ns(header: Any) -> int:
    """``header.stamp`` in integer nanoseconds."""
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def _stamp_problem(header: Any) -> str | None:
    ns = int(header.stamp.nanosec)
    if not 0 <= ns < 1_000_000_000:
        return f"header.stamp.nanosec = {ns} is outside [0, 1e9)"
    if stamp_ns(header) == 0:
        return "header.stamp is zero (unset), which says nothing about the data's age"
    return None


def yaw_of(q: Any) -> float:
    """Yaw of a unit quaternion message (any tilt is ignored)."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


@dataclass(frozen=True, slots=True)
class Rejected:
    """Why a message was dropped: one of :data:`KINDS` and what was wrong."""

    kind: str
    detail: str


def check_odometry(msg: Any, odom_frame: str, base_frame: str) -> Rejected | None:
    """None when a ``nav_msgs/Odometry`` may act, else why not."""
    if msg.header.frame_id != odom_frame or msg.child_frame_id != base_frame:
        return Rejected(
            "frame",
            f"frames {msg.header.frame_id!r} -> {msg.child_frame_id!r}, "
            f"expected {odom_frame!r} -> {base_frame!r} (--odom-frame, --base-frame)",
        )
    problem = _stamp_problem(msg.header)
    if problem is not None:
        return Rejected("stamp", problem)
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    tw = msg.twist.twist
    named = {
        "pose.position.x": p.x,
        "pose.position.y": p.y,
        "pose.position.z": p.z,
        "pose.orientation.x": q.x,
        "pose.orientation.y": q.y,
        "pose.orientation.z": q.z,
        "pose.orientation.w": q.w,
        "twist.linear.x": tw.linear.x,
        "twist.linear.y": tw.linear.y,
        "twist.angular.z": tw.angular.z,
    }
    for name, value in named.items():
        if not _finite((float(value),)):
            return Rejected("non-finite", f"{name} = {float(value)!r}")
    if not _unit(q):
        n = math.sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w)
        return Rejected("quaternion", f"pose.orientation has norm {n:.6g}, not 1")
    for name, cov in (("pose", msg.pose.covariance), ("twist", msg.twist.covariance)):
        if not _psd(cov, 6):
            return Rejected(
                "covariance", f"{name}.covariance is not symmetric positive semi-definite"
            )
    return None


def odometry_pose(msg: Any) -> tuple[float, float, float]:
    """``(x, y, yaw)`` of an odometry message that passed :func:`check_odometry`."""
    p = msg.pose.pose
    return float(p.position.x), float(p.position.y), yaw_of(p.orientation)


def check_imu(msg: Any) -> Rejected | None:
    """None when a ``sensor_msgs/Imu`` may be used, else why not. A field whose
    covariance has ``-1`` in element 0 is absent (the message's own convention)
    and is not checked. The IMU's frame is its own (``imu_link`` on most robots)
    and is not compared."""
    problem = _stamp_problem(msg.header)
    if problem is not None:
        return Rejected("stamp", problem)
    w = msg.angular_velocity
    if float(msg.angular_velocity_covariance[0]) != -1.0:
        if not _finite((w.x, w.y, w.z)):
            return Rejected("non-finite", f"angular_velocity = ({w.x!r}, {w.y!r}, {w.z!r})")
        if not _psd(msg.angular_velocity_covariance, 3):
            return Rejected("covariance", "angular_velocity_covariance is not PSD")
    a = msg.linear_acceleration
    if float(msg.linear_acceleration_covariance[0]) != -1.0:
        if not _finite((a.x, a.y, a.z)):
            return Rejected("non-finite", f"linear_acceleration = ({a.x!r}, {a.y!r}, {a.z!r})")
        if not _psd(msg.linear_acceleration_covariance, 3):
            return Rejected("covariance", "linear_acceleration_covariance is not PSD")
    if float(msg.orientation_covariance[0]) != -1.0:
        q = msg.orientation
        if not _finite((q.x, q.y, q.z, q.w)):
            return Rejected("non-finite", "orientation is not finite")
        if not _unit(q):
            return Rejected("quaternion", "orientation is not a unit quaternion")
        if not _psd(msg.orientation_covariance, 3):
            return Rejected("covariance", "orientation_covariance is not PSD")
    return None


def check_command(msg: Any, base_frame: str) -> Rejected | None:
    """None when a ``geometry_msgs/Twist`` or ``TwistStamped`` may drive the wheels.
    A stamped command's frame must be ``base_frame`` or empty (most teleop tools
    leave it empty); every component must be finite, also those the unicycle
    ignores (a NaN anywhere is a broken sender)."""
    header = getattr(msg, "header", None)
    if header is not None and header.frame_id not in ("", base_frame):
        return Rejected("frame", f"frame {header.frame_id!r}, expected {base_frame!r} or ''")
    twist = getattr(msg, "twist", msg)
    lin, ang = twist.linear, twist.angular
    values = (lin.x, lin.y, lin.z, ang.x, ang.y, ang.z)
    if not _finite(float(v) for v in values):
        return Rejected(
            "non-finite", f"linear.x = {float(lin.x)!r}, angular.z = {float(ang.z)!r} (or another)"
        )
    return None


@dataclass
class InputCounts:
    """Dropped messages, by topic and kind; the first of each kind is reported in one line."""

    report: Callable[[str], None] = lambda line: None
    counts: dict[tuple[str, str], int] = field(default_factory=dict)
    lock: threading.Lock = field(default_factory=threading.Lock)

    def drop(self, topic: str, msgtype: str, why: Rejected) -> None:
        key = (topic, why.kind)
        with self.lock:
            first = key not in self.counts
            self.counts[key] = self.counts.get(key, 0) + 1
        if first:
            self.report(
                f"topic {topic}: dropped a {msgtype} ({why.kind}: {why.detail}); "
                "further ones of this kind are counted in /diagnostics"
            )

    def total(self) -> int:
        with self.lock:
            return sum(self.counts.values())

    def values(self) -> dict[str, str]:
        """``{"topic kind": count}`` for a DiagnosticStatus, every kind seen."""
        with self.lock:
            items = sorted(self.counts.items(), key=lambda kv: (kv[0][0], KINDS.index(kv[0][1])))
        return {f"dropped {topic} {kind}": str(n) for (topic, kind), n in items}


#: Messages a sender's new clock epoch must show, rising and paced, before it counts.
EPOCH_MESSAGES = 10
#: How fast the sender's clock may fall behind ours, s/s (NTP's frequency tolerance, 500 ppm).
MAX_CLOCK_DRIFT = 5e-4


@dataclass
class _Stream:
    """One clock epoch of a sender: its first and newest stamps and its lag floor."""

    first: int  # the epoch's first stamp, ns
    stamp: int  # newest stamp, ns
    t_recv: float  # receive time of that message, s (our monotonic clock)
    floor: float  # min over messages of (t_recv - stamp), loosened by MAX_CLOCK_DRIFT
    t_floor: float  # when the floor was last updated
    t_first: float  # receive time of the epoch's first message
    n: int = 1  # messages taken

    @classmethod
    def start(cls, stamp: int, t_recv: float) -> _Stream:
        return cls(stamp, stamp, t_recv, t_recv - stamp * 1e-9, t_recv, t_recv)

    def floor_at(self, t: float) -> float:
        return self.floor + MAX_CLOCK_DRIFT * (t - self.t_floor)

    def lead(self, stamp: int, t_recv: float) -> float:
        """How far a stamp runs ahead of this epoch's clock, s (> 0: ahead)."""
        return self.floor_at(t_recv) - (t_recv - stamp * 1e-9)

    def age(self, now: float) -> float:
        """The newest data's age: the larger of the time since it arrived and its stamp's
        age measured against the fastest delivery seen (the lag floor)."""
        by_stamp = now - self.stamp * 1e-9 - self.floor_at(now)
        return max(now - self.t_recv, by_stamp)

    def take(self, stamp: int, t_recv: float) -> None:
        lag = t_recv - stamp * 1e-9
        self.floor, self.t_floor = min(self.floor_at(t_recv), lag), t_recv
        self.stamp, self.t_recv = stamp, t_recv
        self.n += 1


class Freshness:
    """How old the newest odometry is, from its receive time and its stamp together.

    The rule (docs/ROS2.md, "Freshness"):

    1. Only a message whose stamp is later than every stamp before it counts: a
       driver that republishes an old estimate, or alternates between old ones,
       adds nothing. Its pose is the newest pose.
    2. The newest message's age at time ``now`` (our clock) is the larger of
       ``now - t_recv`` and ``now - stamp - floor``, where ``floor`` is the
       smallest ``t_recv - stamp`` seen (the sender's clock offset plus the
       fastest delivery), loosened by :data:`MAX_CLOCK_DRIFT` per second so that a
       sender's slow clock does not stop the robot hours later. A message that
       arrives late (a backlog after a stall) is as old as its stamp says, even
       though it just arrived. No clock synchronisation is assumed: only
       differences of ``t_recv - stamp`` are used.
    3. A sender's clock that jumps starts a new epoch: stamps from before the
       epoch's first stamp (a restarted simulation, a clock reset), or running
       ahead of the epoch's clock by more than ``timeout`` (a clock stepped
       forward). Such messages do not act at once: they become the newest data
       only when :data:`EPOCH_MESSAGES` of them have risen strictly, paced as in
       2, over at least ``timeout`` of receive time, and the old epoch is stale.
       A stamp inside the epoch's range that is not its newest is a replay and
       never starts an epoch, so no sequence of old stamps counts as fresh.

    The watchdog stops the robot while the age exceeds ``timeout`` (the
    scenario's ``runtime.cmd_vel_timeout``). What the rule cannot tell, without
    synchronised clocks: a sender whose every message is late by the same
    amount from the start (the floor then includes it), and a replay, in order
    and paced like a live clock, of :data:`EPOCH_MESSAGES` or more estimates from
    before the epoch began (a bag played back on the robot's topic).
    """

    def __init__(self, timeout: float) -> None:
        self.timeout = timeout
        self.current: _Stream | None = None
        self.candidate: _Stream | None = None
        self.pose: tuple[float, float, float] | None = None
        self._candidate_pose: tuple[float, float, float] | None = None

    def offer(self, stamp: int, t_recv: float, pose: tuple[float, float, float]) -> bool:
        """Take a valid message received at ``t_recv``; True if it became the newest."""
        cur = self.current
        if cur is None:
            self.current = _Stream.start(stamp, t_recv)
            self.pose = pose
            return True
        if stamp > cur.stamp and cur.lead(stamp, t_recv) <= self.timeout:
            cur.take(stamp, t_recv)
            self.pose = pose
            self.candidate = None
            return True
        if cur.first <= stamp <= cur.stamp:  # a replay: never the start of an epoch
            self.candidate = None
            return False
        cand = self.candidate
        if cand is None or stamp <= cand.stamp or cand.lead(stamp, t_recv) > self.timeout:
            self.candidate, self._candidate_pose = _Stream.start(stamp, t_recv), pose
            return False
        cand.take(stamp, t_recv)
        self._candidate_pose = pose
        if cand.age(t_recv) > self.timeout:  # not paced like a live clock: start again
            self.candidate = _Stream.start(stamp, t_recv)
            return False
        if (
            cand.n >= EPOCH_MESSAGES
            and t_recv - cand.t_first >= self.timeout
            and cur.age(t_recv) > self.timeout
        ):
            self.current, self.candidate = cand, None
            self.pose = self._candidate_pose
            return True
        return False

    def age(self, now: float) -> float:
        """Age of the newest data at ``now``; infinite before the first message."""
        return math.inf if self.current is None else self.current.age(now)
