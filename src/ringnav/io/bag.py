"""Write a run as a ROS 2 bag in MCAP storage, so it opens in Foxglove, PlotJuggler or ``ros2 bag``.

Needs the optional extra ``ringnav[ros]`` (the pure-Python ``rosbags`` package),
imported only when a bag is written. Frames follow REP-103 (x forward, y left,
z up; SI units) and REP-105: poses are in ``odom`` (the plane of the run, which
for a simulated robot coincides with the world), the robot body is
``base_link``. The reference point has its own child frame, ``reference``.

Topics (each only when the run has the signals it needs, see
``docs/LOGS-AND-ANIMATION.md``):

================== ================================ ======================================
topic              type                             source
================== ================================ ======================================
/odom              nav_msgs/msg/Odometry            estimate ``x_hat, y_hat, theta_hat``;
                                                    ground truth when the run has none
/ground_truth/odom nav_msgs/msg/Odometry            ``x, y, theta``
/reference/odom    nav_msgs/msg/Odometry            ``x_r, y_r, theta_r, v_r, omega_r``
/cmd_vel           geometry_msgs/msg/Twist          ``v, omega`` (held to the next sample);
                   (or TwistStamped)                averaged over the publish period
/imu               sensor_msgs/msg/Imu              ``gyro_z, accel_x, accel_y``; ground
                                                    truth rates when absent
/joint_states      sensor_msgs/msg/JointState       ``wheel_pos_*`` (or the integral of
                                                    the speeds), ``wheel_speed_*``
/tracking_error    geometry_msgs/msg/Vector3Stamped ``e1, e2, e3`` of (22)
/tf                tf2_msgs/msg/TFMessage           odom -> base_link from /odom
/ring              nav_msgs/msg/Path                the ring, once, transient-local
================== ================================ ======================================

Time: message ``t`` of the run is stamped ``start_ns + round(t * 1e9)``. The
default start, :data:`~ringnav.io.options.DEFAULT_START_NS` (2023-11-14T22:13:20Z), is fixed so that
one run always gives the same stamps, and is not zero because ROS tools read a
zero stamp as "latest" (tf2). Header stamps equal the bag's receive times.

Twists and the gyro's rate are averaged over each publish period
(:func:`derived_signals`); the estimate's odometry carries the covariance of its
noise model (:mod:`ringnav.estimation.covariance`).
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, Final

import numpy as np

from ringnav.core.errors import ConfigError, require_extra
from ringnav.core.jsonio import dumps
from ringnav.core.provenance import provenance
from ringnav.estimation.covariance import OdometryNoise, pose_covariance, twist_covariance
from ringnav.io.kinematics import body_twist, period_mean, specific_force
from ringnav.io.options import BagOptions
from ringnav.io.outdir import LOCK_NAME, locked, naming
from ringnav.references.base import FloatArray
from ringnav.references.ring import Ring

if TYPE_CHECKING:  # pragma: no cover
    from ringnav.io.messages import Messages
    from ringnav.io.results import RunResult

#: rosbag2 metadata version written (9: the newest the ``rosbags`` writer knows).
BAG_VERSION: Final = 9

ESTIMATE = ("x_hat", "y_hat", "theta_hat")
GROUND_TRUTH = ("x", "y", "theta")
REFERENCE = ("x_r", "y_r", "theta_r", "v_r", "omega_r")
#: Every signal the bag reads when the run has it (others are ignored).
USED = (
    *GROUND_TRUTH,
    *ESTIMATE,
    *REFERENCE,
    *("v", "omega", "e1", "e2", "e3"),
    *("gyro_z", "accel_x", "accel_y", "wheel_speed_left", "wheel_speed_right"),
    *("wheel_pos_left", "wheel_pos_right"),
)


@dataclass(frozen=True, kw_only=True)
class BagSummary:
    """What :func:`write_bag` wrote: the bag folder, messages per topic, the cadence."""

    path: Path
    counts: dict[str, int]
    stride: int
    rate: float
    start_ns: int
    sources: dict[str, str] = field(default_factory=dict)

    @property
    def messages(self) -> int:
        """Total number of messages."""
        return sum(self.counts.values())


def publish_stride(t: FloatArray, rate: float | None) -> int:
    """Samples between two published messages for a run sampled at ``t``."""
    if rate is None or t.size < 2:
        return 1
    dt = float(t[1] - t[0])
    return max(1, round(1.0 / (rate * dt)))


def stamps_ns(t: FloatArray, start_ns: int) -> np.ndarray:
    """Bag time of each run time ``t`` (s), int64 ns."""
    return start_ns + np.rint(np.asarray(t, dtype=np.float64) * 1e9).astype(np.int64)


def _has(signals: Mapping[str, Any], names: tuple[str, ...]) -> bool:
    return all(n in signals for n in names)


def _is_replaceable(path: Path) -> bool:
    """True for a missing path, an empty folder, or a folder holding only a bag."""
    if not path.exists():
        return True
    if not path.is_dir():
        return False
    return all(
        e.is_file() and (e.name == "metadata.yaml" or e.suffix == ".mcap") for e in path.iterdir()
    )


def check_bag_path(path: Path) -> None:
    """Raise :class:`ConfigError` unless a bag may be written (or rewritten) at ``path``."""
    if not _is_replaceable(Path(path)):
        raise ConfigError(
            "bag", f"{path} exists and is not a bag folder; remove it or choose another path"
        )


@contextmanager
def _staged_bag(path: Path) -> Iterator[Path]:
    """Yield where to write the bag; on success it replaces an earlier bag at ``path``.

    The bag is written under a hidden folder beside ``path`` (same file system)
    and renamed into place only when complete, so an error or Ctrl-C leaves any
    earlier bag untouched and no half-written one. A second writer of the same bag
    is refused while this one writes (the lock file ``.NAME.ringnav.lock`` beside
    it, :func:`ringnav.io.outdir.locked`); an :class:`OSError` names ``path``.
    """
    with locked(path.parent, "--bag", name=f".{path.name}{LOCK_NAME}"):
        check_bag_path(path)
        stage = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent))
        try:
            with naming(path, stage / path.name):
                yield stage / path.name
                if path.exists():
                    shutil.rmtree(path)
                os.replace(stage / path.name, path)
        finally:
            shutil.rmtree(stage, ignore_errors=True)


def single_run(signals: Mapping[str, Any]) -> dict[str, FloatArray]:
    """The signals the bag reads, as float arrays, checked to be one run of ``t``'s length."""
    if "t" not in signals:
        raise ConfigError("bag", "the run has no time signal 't'")
    t = np.asarray(signals["t"], dtype=np.float64)
    if t.ndim != 1 or t.size == 0:
        raise ConfigError("bag", f"needs a single run with samples; t has shape {t.shape}")
    out = {"t": t}
    for name in USED:
        if name in signals:
            a = np.asarray(signals[name], dtype=np.float64)
            if a.shape != t.shape:
                raise ConfigError(
                    "bag", f"needs a single run; signal {name!r} has shape {a.shape}, t {t.shape}"
                )
            out[name] = a
    return out


def _integral(t: FloatArray, rate: FloatArray) -> FloatArray:
    """Cumulative trapezoid integral of ``rate`` from 0 at ``t[0]``."""
    out = np.zeros_like(rate)
    out[1:] = np.cumsum(0.5 * (rate[1:] + rate[:-1]) * np.diff(t))
    return out


def derived_signals(
    signals: Mapping[str, Any], stride: int, noise: OdometryNoise | None = None
) -> tuple[dict[str, FloatArray], dict[str, str]]:
    """The rates the bag publishes at every sample, and where each came from.

    Twists, ``/cmd_vel`` and the gyro's rate are means over the publish period
    that starts at the sample (:func:`~ringnav.io.kinematics.period_mean`), so a
    bag published at a fraction of the control rate reports what happened between
    two messages, not one sample of it. With ``noise`` (a run with an estimator),
    the estimate's pose and twist covariances come with it.
    """
    t = np.asarray(signals["t"], dtype=np.float64)
    out: dict[str, FloatArray] = {}
    sources: dict[str, str] = {}

    def mean(a: Any) -> FloatArray:
        return period_mean(np.asarray(a, dtype=np.float64), stride)

    if _has(signals, ("v", "omega")):
        out["cmd_v"], out["cmd_omega"] = mean(signals["v"]), mean(signals["omega"])
    if _has(signals, ("wheel_speed_left", "wheel_speed_right")):
        for side in ("left", "right"):
            speed = np.asarray(signals[f"wheel_speed_{side}"], dtype=np.float64)
            pos = signals.get(f"wheel_pos_{side}")
            out[f"wheel_pos_{side}"] = (
                np.asarray(pos, dtype=np.float64) if pos is not None else _integral(t, speed)
            )
        sources["/joint_states.position"] = (
            "encoder counts" if "wheel_pos_left" in signals else "integrated wheel speed"
        )
    if _has(signals, GROUND_TRUTH) and t.size >= 2:
        vx, vy, wz = body_twist(t, *(np.asarray(signals[n]) for n in GROUND_TRUTH))
        out |= {"gt_vx": mean(vx), "gt_vy": mean(vy), "gt_wz": mean(wz)}
        est = ESTIMATE if _has(signals, ESTIMATE) else GROUND_TRUTH
        sources["/odom"] = "estimate" if est is ESTIMATE else "ground truth"
        out["est_x"], out["est_y"], out["est_theta"] = (np.asarray(signals[n]) for n in est)
        out["est_vx"], out["est_vy"], out["est_wz"] = (
            mean(a) for a in body_twist(t, out["est_x"], out["est_y"], out["est_theta"])
        )
        if noise is not None and est is ESTIMATE:
            out["pose_cov"] = pose_covariance(
                t, out["est_x"], out["est_y"], out["est_theta"], noise
            )
            period = stride * float(t[1] - t[0])
            out["twist_cov"] = np.tile(twist_covariance(noise, period), (t.size, 1))
            sources["/odom.covariance"] = "estimator noise model"
        out["imu_wz"] = mean(signals["gyro_z"]) if "gyro_z" in signals else mean(wz)
        sources["/imu.angular_velocity"] = "gyro_z" if "gyro_z" in signals else "ground truth"
        ax, ay, az = specific_force(t, vx, vy, wz, stride=stride)
        if _has(signals, ("accel_x", "accel_y")):
            ax, ay = np.asarray(signals["accel_x"]), np.asarray(signals["accel_y"])
            sources["/imu.linear_acceleration"] = "accel_x, accel_y"
        else:
            sources["/imu.linear_acceleration"] = "ground truth"
        out |= {"imu_ax": ax, "imu_ay": ay, "imu_az": az}
    return out, sources


def write_run_bag(result: RunResult, path: Path, options: BagOptions | None = None) -> BagSummary:
    """:func:`write_bag` for a :class:`~ringnav.io.results.RunResult` (its ring and scenario).

    A robot-replica run (``plant.kind`` kinematic or mujoco) gives ``/odom`` the
    covariance of its estimator's noise model (:mod:`ringnav.estimation.covariance`).
    """
    noise = None
    if result.scenario.config.plant.kind != "ideal":
        from ringnav.scenarios.build_robot import build_odometry_noise

        noise = build_odometry_noise(result.scenario)
    return write_bag(
        result.trajectory.signals,
        path,
        ring=result.ring,
        params=dict(result.scenario.values),
        options=options,
        noise=noise,
    )


def write_bag(
    signals: Mapping[str, Any],
    path: Path,
    *,
    ring: Ring | None = None,
    params: Mapping[str, Any] | None = None,
    options: BagOptions | None = None,
    noise: OdometryNoise | None = None,
) -> BagSummary:
    """Write a single run's signals (a ``Trajectory.signals`` or CSV columns) as a bag.

    Parameters
    ----------
    signals : mapping of name to 1-D array
        At least ``t``; topics whose signals are absent are not written.
    path : Path
        The bag folder to create (``metadata.yaml`` + one ``.mcap`` file). An empty
        folder or an earlier bag there is replaced; any other content is refused.
    ring : Ring, optional
        The ring published on ``/ring`` (its poses follow ``ring.direction``).
    params : mapping, optional
        The scenario, stored as JSON in the bag's metadata ``custom_data``
        (``ringnav.params``), with the provenance record (``ringnav.core.provenance``:
        versions and, with ``params``, the scenario hash; :mod:`ringnav.core.provenance`).
    options : BagOptions, optional
    noise : OdometryNoise, optional
        The estimator's noise figures: ``/odom`` (when it is the estimate) then
        carries their pose and twist covariances; without, covariances are zero
        ("unknown").

    Returns
    -------
    BagSummary
    """
    require_extra("rosbags.rosbag2", "ros", field="bag", feature="writing a ROS 2 bag")
    from ringnav.io.messages import Messages

    opts = options or BagOptions()
    sig = single_run(signals)
    t = sig["t"]
    stride = publish_stride(t, opts.rate)
    idx = np.arange(0, t.size, stride)
    derived, sources = derived_signals(sig, stride, noise)
    cols = {name: values[idx].tolist() for name, values in {**sig, **derived}.items()}
    stamps = stamps_ns(t[idx], opts.start_ns).tolist()
    msgs = Messages(opts)

    path = Path(path)
    with _staged_bag(path) as tmp:
        counts = _write(tmp, opts, [("", msgs, cols)], stamps, sources, params, ring)
    rate = 1.0 / (stride * (float(t[1] - t[0]))) if t.size > 1 else 0.0
    return BagSummary(
        path=path, counts=counts, stride=stride, rate=rate, start_ns=opts.start_ns, sources=sources
    )


def write_fleet_bag(
    robots: Sequence[Mapping[str, Any]],
    path: Path,
    *,
    ring: Ring | None = None,
    params: Mapping[str, Any] | None = None,
    options: BagOptions | None = None,
) -> BagSummary:
    """Write a fleet run as one bag, robot ``i``'s topics under the namespace ``/robot_i``.

    Each robot gets the single run's topics (:func:`write_bag`) with its own name:
    ``/robot_0/odom``, ``/robot_0/ground_truth/odom``, ``/robot_0/reference/odom``,
    ``/robot_0/cmd_vel``, ``/robot_0/imu``, ``/robot_0/tracking_error``; its frames
    are ``robot_0/base_link`` and ``robot_0/reference`` in the shared ``odom`` (the
    plane of the run). ``/tf`` (every robot's ``odom -> robot_i/base_link``) and
    ``/ring`` are shared. ``robots`` holds each robot's signals, all on one time base.
    """
    require_extra("rosbags.rosbag2", "ros", field="bag", feature="writing a ROS 2 bag")
    from ringnav.io.messages import Messages

    opts = options or BagOptions()
    if not robots:
        raise ConfigError("bag", "a fleet bag needs at least one robot")
    streams: list[Stream] = []
    sources: dict[str, dict[str, str]] = {}
    t = single_run(robots[0])["t"]
    stride = publish_stride(t, opts.rate)
    idx = np.arange(0, t.size, stride)
    for i, signals in enumerate(robots):
        ns = robot_namespace(i)
        sig = single_run(signals)
        if not np.array_equal(sig["t"], t):
            raise ConfigError("bag", f"robot {i}'s samples are not on robot 0's time base")
        derived, sources[ns] = derived_signals(sig, stride)
        cols = {name: values[idx].tolist() for name, values in {**sig, **derived}.items()}
        frames = replace(
            opts,
            base_frame=f"{ns}/{opts.base_frame}",
            reference_frame=f"{ns}/{opts.reference_frame}",
        )
        streams.append((ns, Messages(frames), cols))
    stamps = stamps_ns(t[idx], opts.start_ns).tolist()
    path = Path(path)
    with _staged_bag(path) as tmp:
        counts = _write(tmp, opts, streams, stamps, sources, params, ring)
    rate = 1.0 / (stride * (float(t[1] - t[0]))) if t.size > 1 else 0.0
    return BagSummary(
        path=path, counts=counts, stride=stride, rate=rate, start_ns=opts.start_ns,
        sources={f"{ns}:{k}": v for ns, src in sources.items() for k, v in src.items()},
    )  # fmt: skip


def robot_namespace(i: int) -> str:
    """The namespace of robot ``i`` in a fleet bag: ``robot_<i>``."""
    return f"robot_{i}"


#: One robot's messages in a bag: its namespace ("" for a single run), its message
#: builder (with that robot's frames) and its published columns.
Stream = tuple[str, "Messages", Mapping[str, list[float]]]


def topic_name(namespace: str, topic: str) -> str:
    """``/odom`` of robot ``robot_0`` is ``/robot_0/odom``; ``/tf`` and ``/ring`` are shared."""
    if not namespace or topic in ("/tf", "/ring"):
        return topic
    return f"/{namespace}{topic}"


def _write(
    path: Path,
    opts: BagOptions,
    streams: list[Stream],
    stamps: list[int],
    sources: Any,
    params: Mapping[str, Any] | None,
    ring: Any,
) -> dict[str, int]:
    """Write the streams' messages into ``path``; return the message count per topic."""
    from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer

    counts: dict[str, int] = {}
    writer = Writer(path, version=BAG_VERSION, storage_plugin=StoragePlugin.MCAP)
    if opts.compress:
        writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
    with writer:
        writer.set_custom_data("ringnav.start_ns", str(opts.start_ns))
        writer.set_custom_data("ringnav.sources", dumps(sources, indent=None))
        if params:
            writer.set_custom_data("ringnav.params", dumps(dict(params), indent=None, default=str))
        record = provenance(params) if params else provenance()
        writer.set_custom_data("ringnav.core.provenance", dumps(record, indent=None))
        conns, own = _connections(writer, streams, ring is not None)
        counts.update(dict.fromkeys(conns, 0))

        def emit(topic: str, stamp: int, message: object) -> None:
            writer.write(conns[topic], stamp, streams[0][1].serialize(message))
            counts[topic] += 1

        if ring is not None:
            emit("/ring", stamps[0], streams[0][1].ring_path(ring, stamps[0]))
        for k, stamp in enumerate(stamps):
            for (ns, msgs, cols), mine in zip(streams, own, strict=True):
                for topic, message in _sample_messages(msgs, cols, k, stamp, mine):
                    emit(topic_name(ns, topic), stamp, message)
    return counts


def _connections(
    writer: Any, streams: list[Stream], ring: bool
) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """One connection per topic of the bag (the first stream also carries ``/ring`` when
    ``ring``), and each stream's connections by their un-namespaced topic names."""
    conns: dict[str, Any] = {}
    own: list[dict[str, Any]] = []
    for i, (ns, msgs, cols) in enumerate(streams):
        mine: dict[str, Any] = {}
        for topic, msgtype, latched in msgs.topics(cols, ring and i == 0):
            name = topic_name(ns, topic)
            if name not in conns:
                qos = [msgs.latched_qos()] if latched else []
                conns[name] = writer.add_connection(
                    name, msgtype, typestore=msgs.store, offered_qos_profiles=qos
                )
            mine[topic] = conns[name]
        own.append(mine)
    return conns, own


def _sample_messages(
    msgs: Messages, cols: Mapping[str, list[float]], k: int, stamp: int, topics: Mapping[str, Any]
) -> Iterator[tuple[str, object]]:
    """The messages of published sample ``k``, in a fixed topic order."""
    c = {name: values[k] for name, values in cols.items()}
    if "/odom" in topics:
        est = (c["est_x"], c["est_y"], c["est_theta"], c["est_vx"], c["est_vy"], c["est_wz"])
        cov = (c["pose_cov"], c["twist_cov"]) if "pose_cov" in c else None
        yield "/odom", msgs.odometry(stamp, msgs.opts.base_frame, *est, covariance=cov)
        yield "/tf", msgs.transform(stamp, *est[:3])
    if "/ground_truth/odom" in topics:
        gt = (c["x"], c["y"], c["theta"], c["gt_vx"], c["gt_vy"], c["gt_wz"])
        yield "/ground_truth/odom", msgs.odometry(stamp, msgs.opts.base_frame, *gt)
    if "/reference/odom" in topics:
        ref = (c["x_r"], c["y_r"], c["theta_r"], c["v_r"], 0.0, c["omega_r"])
        yield "/reference/odom", msgs.odometry(stamp, msgs.opts.reference_frame, *ref)
    if "/cmd_vel" in topics:
        yield "/cmd_vel", msgs.command(stamp, c["cmd_v"], c["cmd_omega"])
    if "/imu" in topics:
        yield "/imu", msgs.imu(stamp, c["imu_wz"], c["imu_ax"], c["imu_ay"], c["imu_az"])
    if "/joint_states" in topics:
        yield (
            "/joint_states",
            msgs.joint_state(
                stamp,
                (c["wheel_pos_left"], c["wheel_pos_right"]),
                (c["wheel_speed_left"], c["wheel_speed_right"]),
            ),
        )
    if "/tracking_error" in topics:
        yield "/tracking_error", msgs.vector3(stamp, c["e1"], c["e2"], c["e3"])
