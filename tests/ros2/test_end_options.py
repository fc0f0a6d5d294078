"""Both ends' options share EndOptions: every topic and frame field is checked, a subclass's too."""

from __future__ import annotations

import pytest

from ringnav.core.errors import ConfigError

pytest.importorskip("rosbags.typesys")

from ringnav.ros2.end import EndOptions
from ringnav.ros2.node import NodeOptions
from ringnav.ros2.robot import RobotOptions


def test_both_ends_share_the_common_fields() -> None:
    for cls in (NodeOptions, RobotOptions):
        opts = cls()
        assert isinstance(opts, EndOptions)
        assert (opts.cmd_vel_topic, opts.odom_topic) == ("/cmd_vel", "/odom")
        assert (opts.odom_frame, opts.base_frame, opts.duration) == ("odom", "base_link", None)
    assert NodeOptions(cmd_vel_stamped=False).cmd_vel_type == "geometry_msgs/msg/Twist"
    assert RobotOptions().cmd_vel_type == "geometry_msgs/msg/TwistStamped"


@pytest.mark.parametrize(
    ("cls", "field"),
    [
        (NodeOptions, "odom_topic"),  # declared by EndOptions
        (NodeOptions, "imu_topic"),  # declared by the node, optional
        (NodeOptions, "diagnostics_topic"),
        (RobotOptions, "truth_topic"),
        (RobotOptions, "joint_states_topic"),
    ],
)
def test_every_topic_field_is_a_topic_name(cls: type[EndOptions], field: str) -> None:
    with pytest.raises(ConfigError, match=rf"^{field}: must be a ROS 2 topic name like /odom"):
        cls(**{field: "not a topic"})


def test_an_unset_optional_topic_is_off_and_durations_are_positive() -> None:
    assert NodeOptions(imu_topic=None).imu_topic is None
    for cls in (NodeOptions, RobotOptions):
        with pytest.raises(ConfigError, match=r"^duration: must be > 0, got 0$"):
            cls(duration=0)
    with pytest.raises(ConfigError, match=r"^odom_wait: must be > 0, got -1$"):
        NodeOptions(odom_wait=-1)
    with pytest.raises(ConfigError, match=r"^cmd_vel_timeout: must be > 0, got 0$"):
        RobotOptions(cmd_vel_timeout=0)
