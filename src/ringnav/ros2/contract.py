"""The ROS 2 wire contract of ``rmw_zenoh``, as ringnav speaks it (no extra needed).

A stock ROS 2 (Jazzy, Kilted) with ``RMW_IMPLEMENTATION=rmw_zenoh_cpp`` maps every
topic onto Zenoh as follows (``docs/ROS2.md`` has the whole contract and how to
check it from a ROS 2 machine):

* **Data** is a Zenoh ``put`` on the key expression
  ``<domain>/<topic without leading slash>/<DDS type name>/<RIHS01 type hash>``,
  e.g. ``0/cmd_vel/geometry_msgs::msg::dds_::TwistStamped_/RIHS01_5f0f...``.
  The payload is the message in CDR, little endian, with its 4-byte
  encapsulation header (``00 01 00 00``), exactly what ``rosbags`` serializes.
* **Attachment** of every put: ``sequence_number`` (int64, from 1),
  ``source_timestamp`` (int64, ns since the epoch), ``source_gid`` (16 bytes), in
  Zenoh's serialization format: two little-endian int64 and the 16 bytes, no keys,
  no length prefix (rmw_zenoh since its 2025 releases; earlier Jazzy binaries
  wrote string keys before each field).
* **Discovery / graph** (what ``ros2 node list`` and ``ros2 topic list`` show)
  is made of Zenoh liveliness tokens, one per node and one per publisher or
  subscription:
  ``@ros2_lv/<domain>/<session zid>/<node id>/<entity id>/<NN|MP|MS>/<enclave>/<namespace>/<node>``
  and, for MP/MS, ``/<topic>/<DDS type name>/<RIHS01 hash>/<QoS>``, with every
  ``/`` inside a name replaced by ``%`` (the empty namespace ``/`` is ``%``).
* **QoS** in the token is ``<reliability>:<durability>:<history>,<depth>:``
  ``<deadline s>,<ns>:<lifespan s>,<ns>:<liveliness>,<lease s>,<ns>``, each field
  left empty when it equals rmw_zenoh's default (reliable, volatile, keep-last 42,
  infinite durations, automatic liveliness), else the number of its
  ``rmw_qos_*_policy_e`` (reliable 1, best effort 2; transient local 1,
  volatile 2; keep last 1, keep all 2).

The RIHS01 hashes below are ROS 2's own (REP-2011, the hash of the type
description), the same in Humble, Jazzy and Kilted for these types;
``tests/ros2/test_contract.py`` checks them against the ``rosbags`` typestores.
"""

from __future__ import annotations

import hashlib
import re
import struct
from dataclasses import dataclass, fields
from typing import Final, Literal

from ringnav.core.errors import ConfigError

#: Admin space of rmw_zenoh's liveliness tokens.
ADMIN_SPACE: Final = "@ros2_lv"

#: RIHS01 type hash of every message type the node and the robot speak.
TYPE_HASHES: Final[dict[str, str]] = {
    "nav_msgs/msg/Odometry": (
        "RIHS01_3cc97dc7fb7502f8714462c526d369e35b603cfc34d946e3f2eda2766dfec6e0"
    ),
    "sensor_msgs/msg/Imu": (
        "RIHS01_7d9a00ff131080897a5ec7e26e315954b8eae3353c3f995c55faf71574000b5b"
    ),
    "geometry_msgs/msg/TwistStamped": (
        "RIHS01_5f0fcd4f81d5d06ad9b4c4c63e3ea51b82d6ae4d0558f1d475229b1121db6f64"
    ),
    "geometry_msgs/msg/Twist": (
        "RIHS01_9c45bf16fe0983d80e3cfe750d6835843d265a9a6c46bd2e609fcddde6fb8d2a"
    ),
    "nav_msgs/msg/Path": (
        "RIHS01_1957a5bb3cee5da65c4e52e52b65a93df227efce4c20f8458b36e73066ca334b"
    ),
    "geometry_msgs/msg/PoseStamped": (
        "RIHS01_10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8"
    ),
    "geometry_msgs/msg/Vector3Stamped": (
        "RIHS01_d4829622288cbb443886e7ea94ea5671a3b1be6bab4ad04224432a65f7d7887a"
    ),
    "diagnostic_msgs/msg/DiagnosticArray": (
        "RIHS01_5a8a36efb05fb25070fa0fb3810290c0e6cd4862b54a8fb975a1ee8dc55a333e"
    ),
    "sensor_msgs/msg/JointState": (
        "RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e"
    ),
    "tf2_msgs/msg/TFMessage": (
        "RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087"
    ),
}

#: rmw_qos_reliability_policy_e, rmw_qos_durability_policy_e, rmw_qos_history_policy_e.
RELIABILITY: Final = {"reliable": 1, "best_effort": 2}
DURABILITY: Final = {"transient_local": 1, "volatile": 2}
HISTORY: Final = {"keep_last": 1, "keep_all": 2}
#: rmw_zenoh's defaults: the QoS fields equal to these are left empty in a token.
DEFAULT_RELIABILITY: Final = "reliable"
DEFAULT_DURABILITY: Final = "volatile"
DEFAULT_DEPTH: Final = 42

_NAME = re.compile(r"^/?[A-Za-z_][A-Za-z0-9_]*(/[A-Za-z_][A-Za-z0-9_]*)*$")
_TYPE = re.compile(r"^([A-Za-z0-9_]+)/msg/([A-Za-z0-9_]+)$")

EntityKind = Literal["NN", "MP", "MS"]


def check_topic(field: str, name: str) -> str:
    """A fully qualified topic name (``/odom``, ``/robot1/cmd_vel``); raises otherwise."""
    if not isinstance(name, str) or not _NAME.match(name):
        raise ConfigError(
            field, f"must be a ROS 2 topic name like /odom (letters, digits, _), got {name!r}"
        )
    return name if name.startswith("/") else "/" + name


def check_frame(field: str, value: object) -> str:
    """A frame id like ``odom`` or ``base_link`` (REP-105): a non-empty name without ``/``."""
    if not isinstance(value, str) or not value or "/" in value:
        raise ConfigError(field, f"must be a frame id like odom (no /), got {value!r}")
    return value


def dds_type_name(msgtype: str) -> str:
    """``geometry_msgs/msg/Twist`` -> ``geometry_msgs::msg::dds_::Twist_`` (the key's type)."""
    m = _TYPE.match(msgtype)
    if m is None:
        raise ConfigError("type", f"must be a ROS 2 message type pkg/msg/Name, got {msgtype!r}")
    return f"{m.group(1)}::msg::dds_::{m.group(2)}_"


def ros_type_name(dds: str) -> str | None:
    """The inverse of :func:`dds_type_name`, or None for anything else."""
    m = re.match(r"^([A-Za-z0-9_]+)::msg::dds_::([A-Za-z0-9_]+)_$", dds)
    return f"{m.group(1)}/msg/{m.group(2)}" if m else None


def type_hash(msgtype: str) -> str:
    """The RIHS01 hash of a type ringnav speaks."""
    try:
        return TYPE_HASHES[msgtype]
    except KeyError:
        raise ConfigError("type", f"ringnav does not speak {msgtype!r}") from None


def topic_keyexpr(domain: int, topic: str, msgtype: str) -> str:
    """The Zenoh key expression of ``topic`` carrying ``msgtype`` in ROS domain ``domain``."""
    return f"{domain}/{topic.strip('/')}/{dds_type_name(msgtype)}/{type_hash(msgtype)}"


def topic_wildcard(domain: int, topic: str) -> str:
    """Every type on ``topic``: to see (and refuse) a publisher of the wrong type."""
    return f"{domain}/{topic.strip('/')}/*/*"


@dataclass(frozen=True, slots=True, kw_only=True)
class Qos:
    """The QoS of one publisher or subscription (what rmw_zenoh puts in its token).

    ``reliability`` is ``reliable`` or ``best_effort``, ``durability``
    ``volatile`` or ``transient_local``, ``depth`` the keep-last depth (>= 1).
    """

    reliability: str = "reliable"
    durability: str = "volatile"
    depth: int = 10

    def __post_init__(self) -> None:
        if self.reliability not in RELIABILITY:
            raise ConfigError("qos.reliability", f"must be one of {sorted(RELIABILITY)}")
        if self.durability not in DURABILITY:
            raise ConfigError("qos.durability", f"must be one of {sorted(DURABILITY)}")
        if isinstance(self.depth, bool) or not isinstance(self.depth, int) or self.depth < 1:
            raise ConfigError("qos.depth", f"must be an integer >= 1, got {self.depth!r}")

    def keyexpr(self) -> str:
        """The QoS part of a liveliness token."""
        rel = "" if self.reliability == DEFAULT_RELIABILITY else str(RELIABILITY[self.reliability])
        dur = "" if self.durability == DEFAULT_DURABILITY else str(DURABILITY[self.durability])
        depth = "" if self.depth == DEFAULT_DEPTH else str(self.depth)
        # history keep-last is the default; durations infinite; liveliness automatic
        return f"{rel}:{dur}:,{depth}:,:,:,,"


#: A sensor stream (rclcpp's SensorDataQoS: best effort, depth 5).
SENSOR_QOS: Final = Qos(reliability="best_effort", depth=5)
#: Commands and everything else: reliable, depth 10 (rclcpp's default).
DEFAULT_QOS: Final = Qos()


def check_names(options: object) -> None:
    """Check every ``*_topic`` field of the dataclass ``options`` with :func:`check_topic`
    (one that is ``None`` is off) and every ``*_frame`` field with :func:`check_frame`,
    in the order they are declared."""
    for f in fields(options):  # type: ignore[arg-type]
        value = getattr(options, f.name)
        if f.name.endswith("_topic") and value is not None:
            check_topic(f.name, value)
        elif f.name.endswith("_frame"):
            check_frame(f.name, value)


def mangle(name: str) -> str:
    """A name inside a token: every ``/`` becomes ``%``."""
    return name.replace("/", "%")


@dataclass(frozen=True, slots=True, kw_only=True)
class NodeIdentity:
    """Who is speaking: ROS domain, node name and namespace, the Zenoh session id."""

    domain: int
    node: str
    zid: str
    namespace: str = "/"
    enclave: str = "/"
    node_id: int = 0

    def __post_init__(self) -> None:
        if isinstance(self.domain, bool) or not isinstance(self.domain, int):
            raise ConfigError("domain", f"must be an integer, got {self.domain!r}")
        if not 0 <= self.domain <= 232:
            raise ConfigError("domain", f"must be in [0, 232] (ROS_DOMAIN_ID), got {self.domain}")
        if not re.match(r"^[A-Za-z_][A-Za-z0-9_]*$", self.node):
            raise ConfigError(
                "node", f"must be a ROS 2 node name (letters, digits, _), got {self.node!r}"
            )

    def _prefix(self, entity_id: int, kind: EntityKind) -> str:
        return (
            f"{ADMIN_SPACE}/{self.domain}/{self.zid}/{self.node_id}/{entity_id}/{kind}/"
            f"{mangle(self.enclave)}/{mangle(self.namespace)}/{self.node}"
        )

    def node_token(self) -> str:
        """The liveliness token of the node itself."""
        return self._prefix(self.node_id, "NN")

    def endpoint_token(
        self, entity_id: int, kind: EntityKind, topic: str, msgtype: str, qos: Qos
    ) -> str:
        """The liveliness token of a publisher (``MP``) or subscription (``MS``)."""
        return (
            f"{self._prefix(entity_id, kind)}/{mangle(topic)}/{dds_type_name(msgtype)}/"
            f"{type_hash(msgtype)}/{qos.keyexpr()}"
        )


def gid(token: str) -> bytes:
    """A 16-byte GID for an endpoint: a hash of its token, as rmw_zenoh derives its own
    (rmw_zenoh uses XXH3-128; any stable 16 bytes serve, the GID only names the sender)."""
    return hashlib.blake2b(token.encode(), digest_size=16).digest()


def attachment(sequence_number: int, source_timestamp_ns: int, source_gid: bytes) -> bytes:
    """The attachment of a put: int64 sequence number, int64 timestamp, 16-byte GID."""
    if len(source_gid) != 16:
        raise ValueError(f"source_gid must be 16 bytes, got {len(source_gid)}")
    return struct.pack("<qq", sequence_number, source_timestamp_ns) + source_gid


def parse_attachment(data: bytes) -> tuple[int, int, bytes] | None:
    """``(sequence_number, source_timestamp_ns, gid)``, or None if it is not one."""
    if len(data) != 32:
        return None
    seq, stamp = struct.unpack_from("<qq", data)
    return seq, stamp, bytes(data[16:])


def parse_keyexpr(key: str) -> tuple[int, str, str, str] | None:
    """``(domain, topic, msgtype or the DDS name, hash)`` of a data key expression."""
    parts = key.split("/")
    if len(parts) < 4 or not parts[0].isdigit():
        return None
    dds, hash_ = parts[-2], parts[-1]
    return int(parts[0]), "/" + "/".join(parts[1:-2]), ros_type_name(dds) or dds, hash_
