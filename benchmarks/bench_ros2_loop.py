"""Loop-rate jitter and command latency of ``ringnav ros2`` driving ``ringnav ros2-robot``.

Both run as separate processes on loopback Zenoh (peer mode, explicit
``tcp/127.0.0.1`` endpoints, no multicast), exp6 on the kinematic replica, in real
time; a third session in this process observes ``/cmd_vel``. For every command:

* **period**: the interval between the source timestamps (the rmw_zenoh attachment,
  ``time.time_ns`` at the put) of successive commands; jitter is its deviation from
  the 20 ms control period;
* **latency**: this machine's ``time.time_ns`` at the observer's receipt minus the
  command's source timestamp (one hop on loopback, same clock);
* **odometry-to-command**: the node's age of the newest odometry when it commanded
  (the odometry's source timestamp to the command's), which includes the phase
  between the robot's 100 Hz odometry and the node's 50 Hz loop.

Run from the repository root (needs the ``ros2`` extra):

    .venv/bin/python benchmarks/bench_ros2_loop.py --seconds 30 --out benchmarks/RESULTS-ros2.md

Target of the issue: 50 Hz with p99 command latency under 5 ms.
"""

from __future__ import annotations

import argparse
import os
import platform
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np

from machine import cpu_model
from ringnav.ros2.contract import parse_attachment, topic_keyexpr
from ringnav.ros2.transport import Ros2Session, TransportConfig


def _port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _spawn(*args: str) -> subprocess.Popen[bytes]:
    return subprocess.Popen(
        [sys.executable, "-m", "ringnav", *args, "--quiet"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )


def measure(seconds: float) -> dict[str, np.ndarray]:
    p_obs, p_node = _port(), _port()
    ep = "tcp/127.0.0.1:{}".format
    observer = Ros2Session(TransportConfig(listen=(ep(p_obs),), connect=()), "bench_observer")
    lock = threading.Lock()
    cmd: list[tuple[int, int]] = []  # (source ns, receive ns)
    odom: list[int] = []  # source ns

    def on_cmd(sample: object) -> None:
        t = time.time_ns()
        att = parse_attachment(sample.attachment.to_bytes())  # type: ignore[attr-defined]
        if att is not None:
            with lock:
                cmd.append((att[1], t))

    def on_odom(sample: object) -> None:
        att = parse_attachment(sample.attachment.to_bytes())  # type: ignore[attr-defined]
        if att is not None:
            with lock:
                odom.append(att[1])

    observer.z.declare_subscriber(
        topic_keyexpr(0, "/cmd_vel", "geometry_msgs/msg/TwistStamped"), on_cmd
    )
    observer.z.declare_subscriber(topic_keyexpr(0, "/odom", "nav_msgs/msg/Odometry"), on_odom)
    scenario = ("exp6", "--set", "plant.kind=kinematic")
    node = _spawn("ros2", *scenario, "--listen", ep(p_node), "--connect", ep(p_obs))
    time.sleep(1.0)
    robot = _spawn("ros2-robot", *scenario, "--connect", ep(p_node), "--connect", ep(p_obs))
    try:
        deadline = time.monotonic() + 30.0
        while not odom and time.monotonic() < deadline:
            time.sleep(0.05)
        if not odom:
            raise SystemExit("no odometry from ringnav ros2-robot within 30 s")
        time.sleep(1.0)  # past the start
        with lock:
            start = len(cmd)
        time.sleep(seconds)
        with lock:
            c = np.array(cmd[start:], dtype=np.int64)
            o = np.array(odom, dtype=np.int64)
    finally:
        for p in (robot, node):
            p.send_signal(signal.SIGTERM)
            p.wait(timeout=15)
        observer.close()
    sent, recv = c[:, 0], c[:, 1]
    newest = o[np.searchsorted(o, sent, side="right") - 1]
    return {
        "period_ms": np.diff(sent) / 1e6,
        "latency_ms": (recv - sent) / 1e6,
        "odom_to_cmd_ms": (sent - newest) / 1e6,
    }


def _row(name: str, a: np.ndarray) -> str:
    p = np.percentile(a, [50, 99, 100])
    return f"| {name} | {a.size} | {np.mean(a):.3f} | {p[0]:.3f} | {p[1]:.3f} | {p[2]:.3f} |"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=30.0, help="measured seconds (default 30)")
    ap.add_argument("--out", type=Path, default=Path("benchmarks/RESULTS-ros2.md"))
    args = ap.parse_args()
    load_before = os.getloadavg()[0]
    m = measure(args.seconds)
    load_after = os.getloadavg()[0]
    jitter = np.abs(m["period_ms"] - 20.0)
    rate = 1e3 / float(np.mean(m["period_ms"]))
    lines = [
        "# ROS 2 loop over Zenoh: rate, jitter, command latency",
        "",
        "`ringnav ros2 exp6 --set plant.kind=kinematic` driving `ringnav ros2-robot` (same",
        "scenario) in two processes over loopback Zenoh (peer mode, explicit tcp/127.0.0.1",
        "endpoints, no multicast), real time; an observer session in the benchmark's process.",
        f"Measured over {args.seconds:g} s:",
        "",
        f"    python benchmarks/bench_ros2_loop.py --seconds {args.seconds:g} --out {args.out}",
        "",
        f"Command rate: **{rate:.2f} Hz** (target 50 Hz).",
        "",
        "| quantity (ms) | samples | mean | p50 | p99 | max |",
        "|---|---|---|---|---|---|",
        _row("command period", m["period_ms"]),
        _row("jitter, abs(period - 20 ms)", jitter),
        _row("command latency, put to receipt", m["latency_ms"]),
        _row("odometry-to-command age", m["odom_to_cmd_ms"]),
        "",
        "The latency is one Zenoh hop on loopback (node to observer), from the rmw_zenoh",
        "attachment's source timestamp to the receipt, both on this machine's clock. The",
        "odometry-to-command age includes the phase between the robot's 100 Hz odometry",
        "and the node's 50 Hz loop (up to 10 ms by construction) and the node's own work.",
        "",
        f"Machine: {cpu_model()}, {os.cpu_count()} logical CPUs (shared with other jobs:",
        f"1-minute load average {load_before:.1f} before the run, {load_after:.1f} after),",
        f"Python {platform.python_version()}, {platform.system()} {platform.release()}.",
        "On a loaded machine the tail (p99, max) is the scheduler's, not the loop's.",
        "",
    ]
    args.out.write_text("\n".join(lines), encoding="utf-8")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
