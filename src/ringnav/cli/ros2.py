"""The ``ringnav ros2`` and ``ringnav ros2-robot`` commands (parsing only; the rest is lazy)."""

from __future__ import annotations

import argparse
import contextlib
import importlib.util
import logging
import os
import signal
import sys
import threading
from collections.abc import Iterator
from typing import Any

import ringnav.drivers.options as opt
from ringnav.core.errors import ConfigError

_ROS2 = "pip install 'ringnav[ros2]'"

#: The topics of each end, as ``--NAME`` options: ``name: (default, help)``. An
#: option sets the ``NAME_topic`` field of the end's options (``truth_topic`` its own).
_NODE_TOPICS: dict[str, tuple[str | None, str]] = {
    "odom": ("/odom", "nav_msgs/Odometry input (default /odom)"),
    "imu": (None, "optional sensor_msgs/Imu input, counted in the diagnostics"),
    "cmd_vel": ("/cmd_vel", "command output (default /cmd_vel)"),
    "reference_pose": ("/reference/pose", "PoseStamped output"),
    "reference_path": ("/reference/path", "rolling Path output"),
    "tracking_error": ("/tracking_error", "Vector3Stamped output"),
    "diagnostics": ("/diagnostics", "DiagnosticArray output"),
}
_ROBOT_TOPICS: dict[str, tuple[str | None, str]] = {
    "cmd_vel": ("/cmd_vel", "command input (default /cmd_vel)"),
    "odom": ("/odom", "odometry output (default /odom)"),
    "imu": ("/imu", "gyro output (default /imu)"),
    "joint_states": ("/joint_states", "wheel joints output"),
    "tf": ("/tf", "odom -> base_link transform output (default /tf)"),
    "truth_topic": ("/ground_truth/odom", "ground truth output of the simulation"),
}


#: The options both ends take as they are (``_transport_args``).
_END_OPTIONS = ("odom_frame", "base_frame", "duration")


def _topic_args(p: argparse.ArgumentParser, topics: dict[str, tuple[str | None, str]]) -> None:
    for name, (default, text) in topics.items():
        p.add_argument(f"--{name.replace('_', '-')}", default=default, help=text)


def _topic_values(args: argparse.Namespace, topics: dict[str, Any]) -> dict[str, Any]:
    """The ``*_topic`` fields the options of ``topics`` set."""
    return {
        name if name.endswith("_topic") else f"{name}_topic": getattr(args, name) for name in topics
    }


def _domain_default() -> int:
    raw = os.environ.get("ROS_DOMAIN_ID", "0") or "0"
    return int(opt.DOMAIN.parse(raw, field="ROS_DOMAIN_ID"))


def _transport_args(p: argparse.ArgumentParser, node: str) -> None:
    p.add_argument("scenario", help="bundled scenario name or TOML file")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a scenario key")
    g = p.add_argument_group("transport (Zenoh, rmw_zenoh's wire format; docs/ROS2.md)")
    g.add_argument(
        "--transport",
        choices=("auto", "zenoh", "rclpy"),
        default="auto",
        help="zenoh (pip-installed, rmw_zenoh's wire format) or rclpy (a ROS 2 install's "
        "RMW); auto: rclpy when importable and no --connect/--listen is given, else zenoh",
    )
    opt.add(g, opt.DOMAIN, "ROS domain id (default $ROS_DOMAIN_ID or 0)")
    opt.add(
        g,
        opt.CONNECT,
        "Zenoh endpoint to connect to (default tcp/localhost:7447, rmw_zenoh's router)",
        action="append",
        metavar="ENDPOINT",
    )
    opt.add(g, opt.LISTEN, "Zenoh endpoint to listen on", action="append", metavar="ENDPOINT")
    g.add_argument("--mode", choices=("peer", "client"), default="peer", help="Zenoh mode")
    g.add_argument("--node-name", default=node, help=f"ROS node name (default {node})")
    g.add_argument("--namespace", default="/", help="ROS namespace of the node (default /)")
    g.add_argument(
        "--reliability",
        choices=("reliable", "best_effort"),
        default="reliable",
        help="QoS reliability of the topics (default reliable)",
    )
    opt.add(g, opt.DEPTH, "QoS keep-last depth (default 10)", default=10)
    p.add_argument("--odom-frame", default="odom", help="odometry frame (REP-105, default odom)")
    p.add_argument("--base-frame", default="base_link", help="robot frame (default base_link)")
    p.add_argument(
        "--twist",
        action="store_true",
        help="/cmd_vel as geometry_msgs/Twist instead of TwistStamped",
    )
    opt.add(p, opt.DURATION, "stop after this many seconds (default: never)")
    opt.add(
        p,
        opt.LIVE_PORT,
        (
            "also serve every message to Foxglove on ws://127.0.0.1:PORT (default 8765; "
            "needs pip install 'ringnav[live]')"
        ),
        nargs="?",
        const=8765,
        metavar="PORT",
    )
    p.add_argument(
        "--live-origin",
        action="append",
        metavar="ORIGIN",
        help="also serve the live view to pages of this web origin, e.g. "
        "https://app.foxglove.dev (default: local pages and programs only; repeatable)",
    )
    p.add_argument("--quiet", action="store_true", help="print nothing but errors")


def _configure_node(p: argparse.ArgumentParser) -> None:
    _transport_args(p, "ringnav_controller")
    _topic_args(p, _NODE_TOPICS)
    opt.add(p, opt.PATH_SECONDS, "span of the rolling reference path, s (default 5)", default=5.0)
    opt.add(
        p,
        opt.ODOM_WAIT,
        "seconds to wait for the first odometry before giving up (default 10)",
        default=10.0,
    )
    opt.add(
        p,
        opt.MAX_CLOCK_DRIFT,
        (
            "how fast the odometry's stamps may fall behind this machine's clock, s/s "
            "(default 5e-4, NTP's tolerance; 0.2 for a simulator at real-time factor 0.8); "
            "docs/ROS2.md, Freshness"
        ),
        default=5e-4,
        metavar="RATE",
    )
    p.set_defaults(handler=cmd_ros2)


def _configure_robot(p: argparse.ArgumentParser) -> None:
    _transport_args(p, "ringnav_robot")
    _topic_args(p, _ROBOT_TOPICS)
    p.add_argument("--no-truth", action="store_true", help="do not publish /ground_truth/odom")
    opt.add(
        p,
        opt.CMD_VEL_TIMEOUT,
        "stop the wheels when the newest command is older, s (default 0.5)",
        default=0.5,
    )
    p.add_argument(
        "--cmd-vel-frame",
        action="append",
        metavar="FRAME",
        help="also accept TwistStamped commands in this frame (repeatable; the base frame "
        "and an empty frame always are; teleop_twist_joy stamps 'teleop_twist_joy')",
    )
    p.set_defaults(handler=cmd_ros2_robot)


def add_commands(sub: Any) -> None:
    """Add ``ros2`` and ``ros2-robot`` to the ``ringnav`` subcommands."""
    _configure_node(
        sub.add_parser(
            "ros2",
            help=f"run SCENARIO's controller as a live ROS 2 node over Zenoh (needs {_ROS2})",
        )
    )
    _configure_robot(
        sub.add_parser(
            "ros2-robot",
            help=f"serve SCENARIO's simulated robot over ROS 2 (Zenoh; needs {_ROS2})",
        )
    )


def _qos(args: argparse.Namespace) -> Any:
    from ringnav.ros2.contract import Qos

    return Qos(reliability=args.reliability, depth=args.depth)


def _transport(args: argparse.Namespace) -> str:
    """The transport ``--transport`` selects (auto: rclpy if importable, unless endpoints)."""
    endpoints = bool(args.connect or args.listen)
    if args.transport == "rclpy" and endpoints:
        raise ConfigError(
            "--transport", "--connect/--listen are Zenoh endpoints; rclpy uses its RMW's config"
        )
    if args.transport != "auto":
        return str(args.transport)
    return "rclpy" if not endpoints and importlib.util.find_spec("rclpy") else "zenoh"


def _session(args: argparse.Namespace, say: Any) -> Any:
    from ringnav.ros2.transport import DEFAULT_ROUTER, Ros2Session, TransportConfig

    domain = _domain_default() if args.domain is None else args.domain
    if _transport(args) == "rclpy":
        from ringnav.ros2.rclpy_session import RclpySession

        return RclpySession(args.node_name, domain=domain, namespace=args.namespace)
    listen = tuple(args.listen or ())
    connect = tuple(args.connect or ()) or (() if listen else (DEFAULT_ROUTER,))
    config = TransportConfig(
        domain=domain,
        mode=args.mode,
        connect=connect,
        listen=listen,
    )
    return Ros2Session(config, args.node_name, namespace=args.namespace, on_problem=say)


@contextlib.contextmanager
def _live(args: argparse.Namespace, session: Any, say: Any) -> Iterator[None]:
    """With ``--live PORT``: mirror the session's messages to a Foxglove server."""
    if args.live is None:
        if args.live_origin:
            raise ConfigError("--live-origin", "names who may see the live view: give --live too")
        yield
        return
    from ringnav.ros2.live import LiveView

    view = LiveView(args.live, origins=tuple(args.live_origin or ()), on_refused=say)
    session.tap = view.tap
    say(f"Foxglove live view on ws://127.0.0.1:{view.port}")
    try:
        yield
    finally:
        session.tap = None
        view.close()


def _stop_on_sigterm() -> threading.Event:
    stop = threading.Event()
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, lambda *_: stop.set())
    return stop


def _printer(quiet: bool, name: str) -> Any:
    def say(line: str) -> None:
        if not quiet:
            print(f"ringnav {name}: {line}", file=sys.stderr, flush=True)

    return say


def cmd_ros2(args: argparse.Namespace) -> int:
    """``ringnav ros2``: the live controller node."""
    from ringnav.ros2.node import ControllerNode, NodeOptions
    from ringnav.scenarios.engines import check_engine
    from ringnav.scenarios.fields import values_of
    from ringnav.scenarios.loader import load_scenario

    # the node says what the watchdog does in its own lines (and on /diagnostics)
    logging.getLogger("ringnav.runtime").addHandler(logging.NullHandler())
    sc = load_scenario(args.scenario, args.set or [])
    check_engine(sc)  # the same keys as `ringnav run` models, refused before anything starts
    say = _printer(args.quiet, "ros2")
    qos = _qos(args)
    opts = NodeOptions(
        **_topic_values(args, _NODE_TOPICS),
        **values_of(args, ("path_seconds", "odom_wait", "max_clock_drift", *_END_OPTIONS)),
        cmd_vel_stamped=not args.twist,
        qos=qos,
        odom_qos=qos,
    )

    def problem(line: str) -> None:  # a wrong or bad input: said even with --quiet
        print(f"ringnav ros2: {line}", file=sys.stderr, flush=True)

    session = _session(args, problem)
    with session, _live(args, session, say):
        node = ControllerNode(sc, session, opts, report=problem)
        kind = "Twist" if args.twist else "TwistStamped"
        say(
            f"node {session.identity.node} on domain {session.config.domain}: waiting for "
            f"{args.odom}, commanding {args.cmd_vel} ({kind}) at {1 / node.config.dt:g} Hz"
        )
        summary = node.run(_stop_on_sigterm(), say)
    say(
        f"stopped after {summary.periods} periods ({summary.odometry} odometry messages, "
        f"{sum(1 for _, k in summary.events if k == 'watchdog_stop')} watchdog stops, "
        f"{summary.skipped} periods skipped)"
    )
    return 1 if summary.status == "diverged" else 0


def cmd_ros2_robot(args: argparse.Namespace) -> int:
    """``ringnav ros2-robot``: the simulated robot over ROS 2."""
    from ringnav.ros2.robot import RobotOptions, RobotServer
    from ringnav.scenarios.engines import check_engine
    from ringnav.scenarios.fields import values_of
    from ringnav.scenarios.loader import load_scenario

    sc = load_scenario(args.scenario, args.set or [])
    if sc.config.plant.kind == "ideal":
        raise ConfigError(
            "plant.kind", "ros2-robot serves a robot replica: set plant.kind=kinematic or mujoco"
        )
    check_engine(sc)
    say = _printer(args.quiet, "ros2-robot")
    opts = RobotOptions(
        **_topic_values(args, _ROBOT_TOPICS),
        **values_of(args, ("cmd_vel_timeout", *_END_OPTIONS)),
        cmd_vel_stamped=not args.twist,
        truth=not args.no_truth,
        qos=_qos(args),
        cmd_vel_frames=tuple(args.cmd_vel_frame or ()),
    )

    def problem(line: str) -> None:  # a wrong or bad input: said even with --quiet
        print(f"ringnav ros2-robot: {line}", file=sys.stderr, flush=True)

    session = _session(args, problem)
    with session, _live(args, session, say):
        server = RobotServer(sc, session, opts, report=problem)
        say(
            f"robot {session.identity.node} ({sc.config.plant.kind}) on domain "
            f"{session.config.domain}: {args.odom}, {args.imu}, /joint_states, /tf; "
            f"listening to {args.cmd_vel}"
        )
        sent = server.run(_stop_on_sigterm(), say)
    say(f"stopped after {sent} odometry messages")
    return 0
