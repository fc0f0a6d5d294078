"""A fleet run as one ROS 2 bag: robot ``i``'s topics under ``/robot_i``, read back with rosbags."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from ringnav.cli import main
from ringnav.core.errors import ConfigError
from ringnav.io.bag import topic_name, write_fleet_bag
from ringnav.io.options import DEFAULT_START_NS

pytest.importorskip("rosbags")
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore

STORE = get_typestore(Stores.ROS2_HUMBLE)
PER_ROBOT = ("odom", "ground_truth/odom", "reference/odom", "cmd_vel", "imu", "tracking_error")


def read_bag(path: Path) -> dict[str, list[tuple[int, Any]]]:
    out: dict[str, list[tuple[int, Any]]] = {}
    with Reader(path) as reader:
        for conn, stamp, raw in reader.messages():
            out.setdefault(conn.topic, []).append((stamp, STORE.deserialize_cdr(raw, conn.msgtype)))
    return out


def test_shared_topics_keep_their_names_and_the_others_take_the_namespace() -> None:
    assert topic_name("robot_3", "/odom") == "/robot_3/odom"
    assert topic_name("robot_3", "/reference/odom") == "/robot_3/reference/odom"
    assert topic_name("robot_3", "/tf") == "/tf"
    assert topic_name("", "/odom") == "/odom"


def test_cli_writes_one_namespace_per_robot_and_the_poses_read_back(tmp_path: Path) -> None:
    out, bag = tmp_path / "run", tmp_path / "bag"
    sets = ["sim.t_final=2.0", "sim.dt=0.02", "sim.max_step=0.02", "fleet.n=3"]
    args = ["run", "fleet-splay", "--out", str(out), "--bag", str(bag), "--bag-rate", "0"]
    assert main([*args, "--no-figures", "--quiet", *[a for s in sets for a in ("--set", s)]]) == 0
    msgs = read_bag(bag)
    expected = {"/ring", "/tf"} | {f"/robot_{i}/{t}" for i in range(3) for t in PER_ROBOT}
    assert set(msgs) == expected
    n = 101  # every sample (--bag-rate 0)
    for i in range(3):
        series = np.genfromtxt(out / f"robot_{i}.csv", delimiter=",", names=True)
        odom = msgs[f"/robot_{i}/ground_truth/odom"]
        assert len(odom) == n
        for k in (0, 50, 100):
            stamp, m = odom[k]
            assert stamp == DEFAULT_START_NS + round(series["t"][k] * 1e9)
            assert m.child_frame_id == f"robot_{i}/base_link"
            assert m.header.frame_id == "odom"
            assert m.pose.pose.position.x == series["x"][k]
            assert m.pose.pose.position.y == series["y"][k]
            q = m.pose.pose.orientation
            assert math.cos(2 * math.atan2(q.z, q.w) - series["theta"][k]) == pytest.approx(1.0)
        ref = msgs[f"/robot_{i}/reference/odom"][-1][1]
        assert ref.child_frame_id == f"robot_{i}/reference"
        assert ref.pose.pose.position.x == series["x_r"][-1]
        err = msgs[f"/robot_{i}/tracking_error"][10][1]
        assert (err.vector.x, err.vector.y) == (series["e1"][10], series["e2"][10])
    # /tf: one transform per robot and sample, odom -> robot_i/base_link
    frames = [m.transforms[0].child_frame_id for _, m in msgs["/tf"]]
    assert len(frames) == 3 * n
    assert set(frames) == {f"robot_{i}/base_link" for i in range(3)}
    assert len(msgs["/ring"]) == 1


def test_robots_on_different_time_bases_are_refused(tmp_path: Path) -> None:
    t = np.arange(5) * 0.1
    a = {"t": t, "x": t, "y": t, "theta": t}
    b = {**a, "t": t * 2}
    with pytest.raises(ConfigError, match="robot 1's samples are not on robot 0's time base"):
        write_fleet_bag([a, b], tmp_path / "bag")
    assert not (tmp_path / "bag").exists()
