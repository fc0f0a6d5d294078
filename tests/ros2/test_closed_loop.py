"""The closed loop across processes, as on hardware: ``ringnav ros2`` drives ``ringnav
ros2-robot`` over Zenoh on loopback (peer mode, explicit tcp/127.0.0.1 endpoints, no
multicast), in real time.

Section 6's scenario (exp6) on the kinematic replica, 20 s of robot time: the robot
reaches the ring; killing the robot (its odometry) makes the node command exactly zero
within ``cmd_vel_timeout`` of the last odometry (plus one period to notice); a restarted
robot brings the loop back.
"""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest
from zenoh_loopback import endpoint, free_port, wait_for

from ringnav.ros2.transport import Ros2Session, TransportConfig

SCENARIO = ["exp6", "--set", "plant.kind=kinematic"]
RHO = 0.69  # exp6's ring, centred at the origin
TIMEOUT, DT = 0.5, 0.02  # exp6's runtime.cmd_vel_timeout and sim.dt


class Recorder:
    """What an observer on the ROS 2 graph sees, with its receive times."""

    def __init__(self, session: Ros2Session) -> None:
        self.lock = threading.Lock()
        self.cmd: list[tuple[float, float, float]] = []
        self.truth: list[tuple[float, float, float]] = []
        self.odom: list[float] = []
        self.diag: list[tuple[float, str, int]] = []
        session.subscribe("/cmd_vel", "geometry_msgs/msg/TwistStamped", self._cmd)
        session.subscribe("/ground_truth/odom", "nav_msgs/msg/Odometry", self._truth)
        session.subscribe("/odom", "nav_msgs/msg/Odometry", self._odom)
        session.subscribe("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", self._diag)

    def _cmd(self, m: Any, t: float) -> None:
        with self.lock:
            self.cmd.append((t, m.twist.linear.x, m.twist.angular.z))

    def _truth(self, m: Any, t: float) -> None:
        with self.lock:
            self.truth.append((t, m.pose.pose.position.x, m.pose.pose.position.y))

    def _odom(self, m: Any, t: float) -> None:
        with self.lock:
            self.odom.append(t)

    def _diag(self, m: Any, t: float) -> None:
        with self.lock:
            self.diag.extend((t, s.name, int(s.level)) for s in m.status)

    def copy(self, name: str) -> list[Any]:
        with self.lock:
            return list(getattr(self, name))


def spawn(*args: str) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, "-m", "ringnav", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )


@pytest.fixture
def loop() -> Iterator[tuple[Recorder, dict[str, Any]]]:
    p_obs, p_node = free_port(), free_port()
    observer = Ros2Session(
        TransportConfig(listen=(endpoint(p_obs),), connect=()), "ringnav_test_observer"
    )
    procs: dict[str, Any] = {
        "robot_args": (
            "ros2-robot",
            *SCENARIO,
            "--connect",
            endpoint(p_node),
            "--connect",
            endpoint(p_obs),
        )
    }
    rec = Recorder(observer)
    procs["node"] = spawn(
        "ros2", *SCENARIO, "--listen", endpoint(p_node), "--connect", endpoint(p_obs)
    )
    try:
        yield rec, procs
    finally:
        for key in ("robot", "robot2", "node"):
            p = procs.get(key)
            if p is not None and p.poll() is None:
                p.kill()
                p.communicate(timeout=10)
        observer.close()


def radius_errors(truth: list[tuple[float, float, float]], since: float) -> np.ndarray:
    return np.array([abs(math.hypot(x, y) - RHO) for t, x, y in truth if t >= since])


def test_node_and_robot_close_the_loop_across_processes(
    loop: tuple[Recorder, dict[str, Any]],
) -> None:
    rec, procs = loop
    time.sleep(1.0)  # the node is up and waiting for odometry: only zero commands so far
    assert all(v == w == 0.0 for _, v, w in rec.copy("cmd"))
    procs["robot"] = spawn(*procs["robot_args"])

    # 1. 20 s of robot time (100 Hz ground truth): the robot reaches the ring
    wait_for(lambda: len(rec.copy("truth")) >= 2000, 60.0, "20 s of the robot")
    truth = rec.copy("truth")
    t_end = truth[-1][0]
    err = radius_errors(truth, t_end - 5.0)
    assert err.size > 400
    assert float(err.max()) < 0.03, f"radius error {err.max():.4f} m over the last 5 s"
    cmds = rec.copy("cmd")
    assert max(abs(v) for _, v, _ in cmds[-100:]) > 0.1  # circulating, not parked

    # 2. the robot (and its odometry) dies: zero commands within cmd_vel_timeout
    procs["robot"].send_signal(signal.SIGKILL)
    procs["robot"].communicate(timeout=10)
    time.sleep(1.5)
    t_last = rec.copy("odom")[-1]
    limit = t_last + TIMEOUT + 2 * DT + 0.05  # one period to notice, one of jitter, delivery
    after = [(t, v, w) for t, v, w in rec.copy("cmd") if t > t_last]
    zeros = [t for t, v, w in after if v == 0.0 and w == 0.0]
    assert zeros, "no zero command after the odometry stopped"
    first = zeros[0] - t_last
    assert zeros[0] <= limit, f"first zero command {first:.3f} s after the last odometry"
    late = [(t - t_last, v, w) for t, v, w in after if t > limit]
    assert late
    assert all(v == 0.0 and w == 0.0 for _, v, w in late), "a non-zero command on stale odometry"
    stale = [lvl for t, name, lvl in rec.copy("diag") if name == "ringnav: watchdog" and t > t_last]
    assert 2 in stale  # ERROR: odometry stale

    # 3. a restarted robot resumes the loop
    n_odom = len(rec.copy("odom"))
    procs["robot2"] = spawn(*procs["robot_args"])
    wait_for(lambda: len(rec.copy("odom")) > n_odom + 50, 30.0, "the restarted robot's odometry")
    t_back = rec.copy("odom")[n_odom]
    wait_for(
        lambda: any(t > t_back and v != 0.0 for t, v, _ in rec.copy("cmd")),
        5.0,
        "non-zero commands again",
    )
    time.sleep(1.0)
    moved = [(x, y) for t, x, y in rec.copy("truth") if t > t_back]
    assert math.dist(moved[0], moved[-1]) > 0.05  # the new robot drives

    procs["node"].send_signal(signal.SIGTERM)
    _, node_err = procs["node"].communicate(timeout=15)
    assert procs["node"].returncode == 0, node_err
    assert "watchdog stop" in node_err
    assert "watchdog resume" in node_err
    cmds = rec.copy("cmd")
    assert (cmds[-1][1], cmds[-1][2]) == (0.0, 0.0)  # a node that stops leaves zero behind
    procs["robot2"].send_signal(signal.SIGTERM)
    _, robot_err = procs["robot2"].communicate(timeout=15)
    assert procs["robot2"].returncode == 0, robot_err
