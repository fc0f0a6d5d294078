"""The wire contract against ROS 2's own message definitions (the rosbags typestores)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ringnav.core.errors import ConfigError
from ringnav.ros2.contract import (
    SENSOR_QOS,
    TYPE_HASHES,
    NodeIdentity,
    Qos,
    attachment,
    check_topic,
    dds_type_name,
    parse_attachment,
    parse_keyexpr,
    ros_type_name,
    topic_keyexpr,
)

typesys = pytest.importorskip("rosbags.typesys")
Stores, get_typestore = typesys.Stores, typesys.get_typestore


@pytest.mark.parametrize("distro", ["ROS2_JAZZY", "ROS2_KILTED"])
def test_type_hashes_are_ros2s(distro: str) -> None:
    """Every RIHS01 hash in the contract is the one of that distribution's definition."""
    store = get_typestore(getattr(Stores, distro))
    for msgtype, rihs in TYPE_HASHES.items():
        assert store.hash_rihs01(msgtype) == rihs, msgtype
    # and the hash machinery is ROS 2's: std_msgs/String as `ros2 topic info -v` prints it
    assert store.hash_rihs01("std_msgs/msg/String") == (
        "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18"
    )


def test_fields_of_the_types_used() -> None:
    """The fields the node and the robot fill, in ROS 2 Kilted's definitions."""
    store = get_typestore(Stores.ROS2_KILTED)

    def fields(t: str) -> list[str]:
        return [name for name, _ in store.get_msgdef(t).fields]

    assert fields("nav_msgs/msg/Odometry") == ["header", "child_frame_id", "pose", "twist"]
    assert fields("geometry_msgs/msg/TwistStamped") == ["header", "twist"]
    assert fields("geometry_msgs/msg/Twist") == ["linear", "angular"]
    assert fields("nav_msgs/msg/Path") == ["header", "poses"]
    assert fields("sensor_msgs/msg/JointState") == [
        "header",
        "name",
        "position",
        "velocity",
        "effort",
    ]
    assert fields("diagnostic_msgs/msg/DiagnosticStatus") == [
        "level",
        "name",
        "message",
        "hardware_id",
        "values",
    ]
    assert fields("sensor_msgs/msg/Imu")[:3] == ["header", "orientation", "orientation_covariance"]


def test_key_expressions() -> None:
    stamped = TYPE_HASHES["geometry_msgs/msg/TwistStamped"]
    assert topic_keyexpr(0, "/cmd_vel", "geometry_msgs/msg/TwistStamped") == (
        f"0/cmd_vel/geometry_msgs::msg::dds_::TwistStamped_/{stamped}"
    )
    key = topic_keyexpr(7, "/robot1/odom", "nav_msgs/msg/Odometry")
    assert key.startswith("7/robot1/odom/nav_msgs::msg::dds_::Odometry_/RIHS01_")
    assert parse_keyexpr(key) == (
        7,
        "/robot1/odom",
        "nav_msgs/msg/Odometry",
        TYPE_HASHES["nav_msgs/msg/Odometry"],
    )
    assert dds_type_name("tf2_msgs/msg/TFMessage") == "tf2_msgs::msg::dds_::TFMessage_"
    assert ros_type_name("std_msgs::msg::dds_::String_") == "std_msgs/msg/String"
    assert ros_type_name("String") is None
    assert parse_keyexpr("@ros2_lv/0/x") is None
    with pytest.raises(ConfigError, match="pkg/msg/Name"):
        dds_type_name("Twist")
    with pytest.raises(ConfigError, match="does not speak"):
        topic_keyexpr(0, "/x", "std_msgs/msg/String")


def test_liveliness_tokens_and_qos() -> None:
    me = NodeIdentity(domain=0, node="ringnav_controller", zid="abc123")
    assert me.node_token() == "@ros2_lv/0/abc123/0/0/NN/%/%/ringnav_controller"
    token = me.endpoint_token(3, "MP", "/cmd_vel", "geometry_msgs/msg/TwistStamped", Qos())
    assert token == (
        "@ros2_lv/0/abc123/0/3/MP/%/%/ringnav_controller/%cmd_vel/"
        "geometry_msgs::msg::dds_::TwistStamped_/"
        f"{TYPE_HASHES['geometry_msgs/msg/TwistStamped']}/::,10:,:,:,,"
    )
    ns = NodeIdentity(domain=5, node="n", zid="z", namespace="/robot1")
    assert ns.node_token() == "@ros2_lv/5/z/0/0/NN/%/%robot1/n"
    # rmw_zenoh's defaults (reliable, volatile, depth 42) leave every field empty
    assert Qos(depth=42).keyexpr() == "::,:,:,:,,"
    assert SENSOR_QOS.keyexpr() == "2::,5:,:,:,,"
    assert Qos(durability="transient_local", depth=1).keyexpr() == ":1:,1:,:,:,,"
    with pytest.raises(ConfigError, match=r"qos\.depth"):
        Qos(depth=0)
    with pytest.raises(ConfigError, match="domain"):
        NodeIdentity(domain=300, node="n", zid="z")
    with pytest.raises(ConfigError, match="node"):
        NodeIdentity(domain=0, node="bad-name", zid="z")


def test_topic_names() -> None:
    assert check_topic("odom_topic", "odom") == "/odom"
    assert check_topic("odom_topic", "/robot1/odom") == "/robot1/odom"
    for bad in ("", "/", "/odom/", "/1odom", "/od om", "//odom"):
        with pytest.raises(ConfigError, match="odom_topic"):
            check_topic("odom_topic", bad)


def test_attachment_is_zenohs_serialization() -> None:
    """int64 sequence, int64 stamp, 16 bytes: what zenoh-ext serializes for rmw_zenoh."""
    zenoh_ext = pytest.importorskip("zenoh.ext")
    gid = bytes(range(16))
    ours = attachment(42, 1_700_000_000_123_456_789, gid)
    theirs = zenoh_ext.z_serialize(
        (
            zenoh_ext.Int64(42),
            zenoh_ext.Int64(1_700_000_000_123_456_789),
            tuple(zenoh_ext.UInt8(b) for b in gid),
        )
    ).to_bytes()
    assert ours == theirs
    assert parse_attachment(ours) == (42, 1_700_000_000_123_456_789, gid)
    assert parse_attachment(b"short") is None
    with pytest.raises(ValueError, match="16 bytes"):
        attachment(1, 2, b"x")


def test_cdr_round_trip_across_distributions() -> None:
    """What the node serializes (Jazzy's definitions) reads back with Kilted's, and starts
    with the CDR little-endian encapsulation header."""
    from ringnav.io.messages import Messages
    from ringnav.io.options import BagOptions

    jazzy = Messages(BagOptions(), Stores.ROS2_JAZZY)
    kilted = get_typestore(Stores.ROS2_KILTED)
    cov = (np.arange(36.0), np.arange(36.0) / 10)
    odom = jazzy.odometry(
        1_700_000_000_500_000_000, "base_link", 1.0, -2.0, 0.5, 0.3, 0.0, -0.1, covariance=cov
    )
    raw = bytes(jazzy.serialize(odom))
    assert raw[:4] == b"\x00\x01\x00\x00"
    back = kilted.deserialize_cdr(raw, "nav_msgs/msg/Odometry")
    assert back.header.stamp.sec == 1_700_000_000
    assert back.header.stamp.nanosec == 500_000_000
    assert (back.header.frame_id, back.child_frame_id) == ("odom", "base_link")
    assert back.pose.pose.position.y == -2.0
    assert 2 * math.atan2(back.pose.pose.orientation.z, back.pose.pose.orientation.w) == (
        pytest.approx(0.5)
    )
    np.testing.assert_array_equal(back.pose.covariance, cov[0])
    np.testing.assert_array_equal(back.twist.covariance, cov[1])
    twist = jazzy.T["geometry_msgs/msg/TwistStamped"](
        header=jazzy.header(5, "base_link"), twist=jazzy.twist(0.25, -1.5)
    )
    back = kilted.deserialize_cdr(bytes(jazzy.serialize(twist)), "geometry_msgs/msg/TwistStamped")
    assert (back.twist.linear.x, back.twist.angular.z) == (0.25, -1.5)


@pytest.mark.parametrize("bad", ["", "odom/child", 3])
def test_frame_ids_are_names_without_a_slash(bad: object) -> None:
    from ringnav.ros2.contract import check_frame
    from ringnav.ros2.node import NodeOptions
    from ringnav.ros2.robot import RobotOptions

    assert check_frame("odom_frame", "odom") == "odom"
    with pytest.raises(ConfigError, match=r"^base_frame: must be a frame id like odom"):
        NodeOptions(base_frame=bad)  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match=r"^cmd_vel_frames: must be a frame id like odom"):
        RobotOptions(cmd_vel_frames=("base_link", bad))  # type: ignore[arg-type]
