"""How a run is written as a ROS 2 bag: the options shared by :mod:`.bag` and :mod:`.messages`.

Needs no optional extra, so a bag can be configured (and its options checked)
before ``rosbags`` is imported.
"""

from __future__ import annotations

from dataclasses import dataclass

from ringnav.core.errors import ConfigError, require_positive

#: Bag time of run time 0, ns since the Unix epoch (1.7e9 s: 2023-11-14T22:13:20Z).
DEFAULT_START_NS = 1_700_000_000 * 10**9


@dataclass(frozen=True, slots=True, kw_only=True)
class BagOptions:
    """How a run is written as a bag.

    Attributes
    ----------
    rate : float or None
        Publish rate, Hz: every ``round(1 / (rate * dt))``-th control sample is
        published (at least every sample). ``None`` publishes every sample. The
        default 100 Hz keeps a 1 kHz run's bag ten times smaller; Odometry twists
        and IMU rates are still computed from every sample.
    start_ns : int
        Bag time of run time 0, ns since the Unix epoch (>= 1).
    odom_frame, base_frame, reference_frame : str
        Frame ids (REP-105 ``odom`` and ``base_link``; the reference point's frame).
    ring_points : int
        Segments of the closed ``/ring`` path (>= 3): ``ring_points + 1`` poses, the
        last repeating the first.
    cmd_vel_stamped : bool
        Write ``/cmd_vel`` as ``geometry_msgs/TwistStamped`` (in ``base_frame``), the
        only type diff_drive_controller accepts since ROS 2 Jazzy, instead of ``Twist``.
    compress : bool
        zstd-compress the MCAP chunks (rosbag2's "storage" compression mode, read
        natively by Foxglove, PlotJuggler and ``ros2 bag``); about 10x smaller here.
    """

    rate: float | None = 100.0
    start_ns: int = DEFAULT_START_NS
    odom_frame: str = "odom"
    base_frame: str = "base_link"
    reference_frame: str = "reference"
    ring_points: int = 360
    compress: bool = True
    cmd_vel_stamped: bool = False

    def __post_init__(self) -> None:
        if self.rate is not None:
            require_positive("rate", self.rate)
        if isinstance(self.start_ns, bool) or not isinstance(self.start_ns, int):
            raise ConfigError("start_ns", f"must be an integer of ns, got {self.start_ns!r}")
        if self.start_ns < 1:
            raise ConfigError("start_ns", f"must be >= 1 ns, got {self.start_ns}")
        if not isinstance(self.ring_points, int) or self.ring_points < 3:
            raise ConfigError("ring_points", f"must be an integer >= 3, got {self.ring_points!r}")
        for name in ("odom_frame", "base_frame", "reference_frame"):
            value = getattr(self, name)
            if not isinstance(value, str) or not value:
                raise ConfigError(name, f"must be a non-empty frame id, got {value!r}")
