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
from collections import deque
from collections.abc import Callable, Collection, Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ringnav.core.fastmath import ARGUMENT_BOUND

#: Largest squared-norm error ``| |q|^2 - 1 |`` of an orientation accepted as a unit quaternion.
QUATERNION_TOLERANCE = 1e-3
#: Tolerance of the symmetry and positive semi-definiteness of a covariance, relative to
#: its largest entry: a covariance computed in float32 (eps 1.2e-7, times the size 6)
#: passes, a negative variance does not.
COVARIANCE_TOLERANCE = 1e-6
#: Any used number at or beyond this magnitude counts as non-finite (m, rad, m/s, rad/s):
#: the bound the engines' accuracy contract puts on states and inputs.
MAGNITUDE_BOUND = ARGUMENT_BOUND
#: ``(x, y, yaw)`` of an odometry message.
Pose = tuple[float, float, float]

#: Kinds of dropped messages, in the order the diagnostics list them.
KINDS = ("non-finite", "quaternion", "covariance", "frame", "stamp", "malformed")


def _finite(values: Iterable[float]) -> bool:
    return all(math.isfinite(v) and abs(v) < MAGNITUDE_BOUND for v in values)


def _unit(q: Any) -> bool:
    n2 = q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w
    return abs(n2 - 1.0) <= QUATERNION_TOLERANCE


def _psd(values: Any, n: int) -> bool:
    """Symmetric positive semi-definite to :data:`COVARIANCE_TOLERANCE` of the largest
    entry. The matrix is scaled by that entry first, so no value (up to the largest
    double) overflows on the way."""
    c = np.asarray(values, dtype=np.float64)
    if c.size != n * n or not np.all(np.isfinite(c)):
        return False
    scale = float(np.max(np.abs(c)))
    if scale == 0.0:
        return True
    c = c.reshape(n, n) / scale
    if np.max(np.abs(c - c.T)) > COVARIANCE_TOLERANCE:
        return False
    try:
        return bool(np.min(np.linalg.eigvalsh(0.5 * (c + c.T))) >= -COVARIANCE_TOLERANCE)
    except np.linalg.LinAlgError:
        return False


def stamp_ns(header: Any) -> int:
    """``header.stamp`` in integer nanoseconds."""
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def _stamp_problem(header: Any) -> str | None:
    ns = int(header.stamp.nanosec)
    if not 0 <= ns < 1_000_000_000:
        return f"header.stamp.nanosec = {ns} is outside [0, 1e9)"
    ns_total = stamp_ns(header)
    if ns_total == 0:
        return "header.stamp is zero (unset), which says nothing about the data's age"
    if ns_total < 0:
        return f"header.stamp.sec = {int(header.stamp.sec)} is negative"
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
    # a leading "/" (ROS 1's global frame names) names the same frame
    if (msg.header.frame_id.removeprefix("/"), msg.child_frame_id.removeprefix("/")) != (
        odom_frame,
        base_frame,
    ):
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


def odometry_pose(msg: Any) -> Pose:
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
    for name in ("angular_velocity", "linear_acceleration"):
        v, cov = getattr(msg, name), getattr(msg, f"{name}_covariance")
        if float(cov[0]) == -1.0:  # absent
            continue
        if not _finite((v.x, v.y, v.z)):
            return Rejected("non-finite", f"{name} = ({v.x!r}, {v.y!r}, {v.z!r})")
        if not _psd(cov, 3):
            return Rejected("covariance", f"{name}_covariance is not PSD")
    if float(msg.orientation_covariance[0]) != -1.0:
        q = msg.orientation
        if not _finite((q.x, q.y, q.z, q.w)):
            return Rejected("non-finite", "orientation is not finite")
        if not _unit(q):
            return Rejected("quaternion", "orientation is not a unit quaternion")
        if not _psd(msg.orientation_covariance, 3):
            return Rejected("covariance", "orientation_covariance is not PSD")
    return None


def check_command(msg: Any, frames: Collection[str]) -> Rejected | None:
    """None when a ``geometry_msgs/Twist`` or ``TwistStamped`` may drive the wheels.
    A stamped command's frame must be one of ``frames`` (the base frame, empty, and
    those ``ros2-robot --cmd-vel-frame`` adds: teleop_twist_joy stamps its own);
    every component must be finite, also those the unicycle ignores (a NaN
    anywhere is a broken sender)."""
    header = getattr(msg, "header", None)
    if header is not None and header.frame_id.removeprefix("/") not in frames:
        allowed = ", ".join(repr(f) for f in sorted(frames))
        return Rejected(
            "frame", f"frame {header.frame_id!r}, expected one of {allowed} (--cmd-vel-frame)"
        )
    twist = getattr(msg, "twist", msg)
    lin, ang = twist.linear, twist.angular
    values = (lin.x, lin.y, lin.z, ang.x, ang.y, ang.z)
    if not _finite(float(v) for v in values):
        return Rejected(
            "non-finite", f"linear.x = {float(lin.x)!r}, angular.z = {float(ang.z)!r} (or another)"
        )
    return None


def guarded(check: Callable[[], Rejected | None]) -> Rejected | None:
    """``check()``, with any exception it raises (a message of an odd shape) a
    ``malformed`` rejection: an input callback must never raise into the transport."""
    try:
        return check()
    except Exception as exc:  # whatever a message does, it is dropped
        return Rejected("malformed", f"{type(exc).__name__}: {exc}")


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
#: How fast the sender's clock may fall behind ours by default, s/s (NTP's frequency
#: tolerance, 500 ppm); ``ringnav ros2 --max-clock-drift`` sets it.
MAX_CLOCK_DRIFT = 5e-4
#: Consecutive messages that must arrive faster than the lag floor before it drops:
#: one or two early stamps (a glitch) do not make every later message look old.
FLOOR_CONFIRM = 3
#: The floor loosens by the drift rate at most by this fraction of the timeout between
#: two messages: a silence does not let old data count as fresh.
SILENCE_DRIFT = 0.1
#: A new epoch's lags must stay within this fraction of the timeout of its first lag:
#: a bag played back faster or slower than real time is no live clock.
EPOCH_JITTER = 0.2


@dataclass
class _Stream:
    """One clock epoch of a sender: its first and newest stamps and its lag floor."""

    first: int  # the epoch's first stamp, ns
    stamp: int  # newest stamp, ns
    t_recv: float  # receive time of that message, s (our monotonic clock)
    floor: float  # the lag floor, s: see Freshness
    t_floor: float  # when the floor was last updated
    t_first: float  # receive time of the epoch's first message
    first_lag: float  # the first message's t_recv - stamp, s
    drift: float  # MAX_CLOCK_DRIFT of the Freshness, s/s
    loosen: float  # the largest loosening between two messages, s
    pose: Pose  # the newest message's pose
    recent: deque[float] = field(default_factory=lambda: deque(maxlen=FLOOR_CONFIRM))
    n: int = 1  # messages taken

    @classmethod
    def start(cls, stamp: int, t_recv: float, pose: Pose, drift: float, loosen: float) -> _Stream:
        lag = t_recv - stamp * 1e-9
        return cls(
            stamp, stamp, t_recv, lag, t_recv, t_recv, lag, drift, loosen, pose, deque([lag])
        )

    def floor_at(self, t: float) -> float:
        return self.floor + min(self.drift * (t - self.t_floor), self.loosen)

    def lead(self, stamp: int, t_recv: float) -> float:
        """How far a stamp runs ahead of this epoch's clock, s (> 0: ahead)."""
        return self.floor_at(t_recv) - (t_recv - stamp * 1e-9)

    def age(self, now: float) -> float:
        """The newest data's age: the larger of the time since it arrived and its stamp's
        age measured against the lag floor."""
        by_stamp = now - self.stamp * 1e-9 - self.floor_at(now)
        return max(now - self.t_recv, by_stamp)

    def take(self, stamp: int, t_recv: float, pose: Pose) -> None:
        lag = t_recv - stamp * 1e-9
        self.pose = pose
        self.recent.append(lag)
        confirmed = max(self.recent) if len(self.recent) == FLOOR_CONFIRM else math.inf
        self.floor, self.t_floor = min(self.floor_at(t_recv), confirmed), t_recv
        self.stamp, self.t_recv = stamp, t_recv
        self.n += 1


class Freshness:
    """How old the newest odometry is, from its receive time and its stamp together.

    The rule (docs/ROS2.md, "Freshness"):

    1. Only a message whose stamp is later than every stamp before it counts: a
       driver that republishes an old estimate, or alternates between old ones,
       adds nothing. Its pose is the newest pose.
    2. The newest message's age at time ``now`` (our clock) is the larger of
       ``now - t_recv`` and ``now - stamp - floor``. The ``floor`` is the
       smallest ``t_recv - stamp`` seen (the sender's clock offset plus the
       fastest delivery) that :data:`FLOOR_CONFIRM` consecutive messages
       confirm, loosened by ``max_drift`` per second while messages flow (at most
       :data:`SILENCE_DRIFT` x ``timeout`` between two messages), so that a
       sender's slow clock does not stop the robot hours later and a silence
       does not excuse old data. A message that arrives late (a backlog after a
       stall) is as old as its stamp says, even though it just arrived. No clock
       synchronisation is assumed: only differences of ``t_recv - stamp`` are used.
    3. A sender's clock that jumps starts a new epoch: stamps from before the
       epoch's first stamp (a restarted simulation, a clock reset), or running
       ahead of the epoch's clock by more than ``timeout`` (a clock stepped
       forward). Such messages do not act at once: they become the newest data
       only when :data:`EPOCH_MESSAGES` of them have risen strictly, with lags
       within :data:`EPOCH_JITTER` x ``timeout`` of the first one's (paced like a
       live clock), over at least ``timeout`` of receive time, and the old epoch
       is stale. A stamp inside the epoch's range that is not its newest is a
       replay and never starts an epoch, so no sequence of old stamps counts as
       fresh.

    The watchdog stops the robot while the age exceeds ``timeout`` (the
    scenario's ``runtime.cmd_vel_timeout``). What the rule cannot tell, without
    synchronised clocks: a sender whose every message is late by the same
    amount from the start (the floor then includes it), and a replay, in order
    and paced like a live clock, of :data:`EPOCH_MESSAGES` or more estimates from
    before the epoch began (a bag played back on the robot's topic).
    """

    def __init__(self, timeout: float, max_drift: float = MAX_CLOCK_DRIFT) -> None:
        self.timeout = timeout
        self.drift, self.loosen = max_drift, SILENCE_DRIFT * timeout
        self.jitter = EPOCH_JITTER * timeout
        self.current: _Stream | None = None
        self.candidate: _Stream | None = None

    @property
    def pose(self) -> Pose | None:
        """The newest valid pose of the current epoch (None before the first message)."""
        return None if self.current is None else self.current.pose

    def _start(self, stamp: int, t_recv: float, pose: Pose) -> _Stream:
        return _Stream.start(stamp, t_recv, pose, self.drift, self.loosen)

    def offer(self, stamp: int, t_recv: float, pose: Pose) -> bool:
        """Take a valid message received at ``t_recv``; True if it became the newest."""
        cur = self.current
        if cur is None:
            self.current = self._start(stamp, t_recv, pose)
            return True
        if stamp > cur.stamp and cur.lead(stamp, t_recv) <= self.timeout:
            cur.take(stamp, t_recv, pose)
            self.candidate = None
            return True
        if cur.first <= stamp <= cur.stamp:  # a replay: never the start of an epoch
            self.candidate = None
            return False
        cand = self.candidate
        lag = t_recv - stamp * 1e-9
        if cand is None or stamp <= cand.stamp or abs(lag - cand.first_lag) > self.jitter:
            self.candidate = self._start(stamp, t_recv, pose)
            return False
        cand.take(stamp, t_recv, pose)
        if (
            cand.n >= EPOCH_MESSAGES
            and t_recv - cand.t_first >= self.timeout
            and cur.age(t_recv) > self.timeout
        ):
            self.current, self.candidate = cand, None
            return True
        return False

    def age(self, now: float) -> float:
        """Age of the newest data at ``now``; infinite before the first message."""
        return math.inf if self.current is None else self.current.age(now)
