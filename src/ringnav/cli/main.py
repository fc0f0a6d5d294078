"""The ``ringnav`` command line: a thin layer over the library.

Every command is one library call: ``run`` is the run and the writer of the scenario's
engine's driver (:func:`ringnav.drivers.table.driver_for`: :func:`ringnav.drivers.runner.run`
and ``write_outputs`` for one robot, their fleet counterparts for a fleet), ``reproduce`` is
:func:`ringnav.reports.reproduce.reproduce`. Bad input exits with status 2 and one line
naming the field and what is allowed; a feature whose optional extra is not
installed exits with status 3 and one line naming the extra to install.
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any, TextIO

import ringnav.drivers.options as opt
from ringnav import __version__
from ringnav.cli.help import document
from ringnav.core.errors import ConfigError, MissingExtraError, require_extra

EXIT_USAGE = 2
#: A requested feature needs an optional extra that is not installed (docs/RELIABILITY.md).
EXIT_MISSING_EXTRA = 3
_ROS = "pip install 'ringnav[ros]'"

#: Subcommands contributed by other modules: name -> (configure parser, handler).
Command = tuple[Callable[[argparse.ArgumentParser], None], Callable[[argparse.Namespace], int]]
EXTRA_COMMANDS: dict[str, tuple[str, Command]] = {}


def cmd_run(args: argparse.Namespace) -> int:
    """``ringnav run``: the scenario's engine (the engine table) and that engine's driver
    (:func:`ringnav.drivers.table.driver_for`: one robot or a fleet)."""
    from ringnav.drivers.table import driver_for
    from ringnav.io.outdir import checked_out
    from ringnav.scenarios.engines import engine_for
    from ringnav.scenarios.loader import load_scenario

    sc = load_scenario(args.scenario, args.set or [])
    args.formats = _formats(args.format)  # checks the extra before simulating
    driver = driver_for(engine_for(sc))
    bag_options = _bag_options(args)  # checks the extra and the flags before simulating
    driver.check_formats(args.formats)
    driver.check_budget(sc)
    with checked_out(args.out):  # locked from before the run until its GIF is written
        return _run_locked(args, sc, Path(args.out), bag_options, driver)


def _run_locked(args: argparse.Namespace, sc: Any, out: Path, bag_options: Any, driver: Any) -> int:
    from ringnav.core.progress import progress_bar

    t0 = time.perf_counter()
    with progress_bar(sc.name, unit="samples", enabled=not args.quiet) as progress:
        result = driver.run(sc, progress=progress)
    driver.write_outputs(result, out, figures=not args.no_figures, formats=args.formats)
    if not args.quiet:
        status, shown = driver.status_line(result)
        print(f"{sc.name}: {status} in {time.perf_counter() - t0:.1f} s; {shown}")
        print(f"wrote {out}/")
    for line in _export(args, result, out, bag_options, driver):
        if not args.quiet:
            print(line)
    return 0 if result.trajectory.ok else 1


def _formats(text: str) -> tuple[str, ...]:
    """The ``--format`` of ``ringnav run``; Parquet needs pyarrow (the ``sweep`` extra)."""
    from ringnav.io.timeseries import parse_formats

    formats = parse_formats(text)
    if "parquet" in formats:
        require_extra("pyarrow", "sweep", field="--format", feature="writing timeseries.parquet")
    return formats


def _bag_options(args: argparse.Namespace) -> Any:
    """The ``--bag`` options, or None; raises the one-line missing-extra error early."""
    if not args.bag:
        return None
    from ringnav.io.bag import BagOptions, check_bag_path
    from ringnav.io.outdir import check_out_dir

    require_extra("rosbags.rosbag2", "ros", field="bag", feature="writing a ROS 2 bag")
    check_bag_path(Path(args.bag))
    check_out_dir(Path(args.bag), field="--bag")
    check_out_dir(Path(args.bag).parent, field="--bag")
    return BagOptions(
        rate=None if args.bag_rate == 0 else args.bag_rate,
        cmd_vel_stamped=args.bag_twist_stamped,
    )


def _export(
    args: argparse.Namespace, result: Any, out: Path, bag_options: Any, driver: Any
) -> list[str]:
    """Write the ``--bag`` and ``--animate`` outputs of ``ringnav run``; one line each."""
    lines = []
    if bag_options is not None:
        t0 = time.perf_counter()
        bag = driver.write_bag(result, Path(args.bag), bag_options)
        lines.append(
            f"wrote bag {bag.path}/ ({bag.messages} messages, {bag.rate:g} Hz, "
            f"{time.perf_counter() - t0:.1f} s)"
        )
    if args.animate:
        t0 = time.perf_counter()
        gif = driver.animate(result, out / "animation.gif")  # written atomically
        lines.append(f"wrote {gif.path} ({gif.frames} frames, {time.perf_counter() - t0:.1f} s)")
    return lines


def cmd_animate(args: argparse.Namespace) -> int:
    """``ringnav animate``."""
    from ringnav.viz.animate import AnimationOptions, animate_run_dir

    options = AnimationOptions(
        fps=args.fps, max_frames=args.max_frames, duration=args.duration, trail=args.trail
    )
    out = Path(args.out) if args.out else None
    gif = animate_run_dir(Path(args.run_dir), out, options, renderer=args.renderer)
    if not args.quiet:
        print(f"wrote {gif.path} ({gif.frames} frames at {gif.fps:g} fps)")
    return 0


def cmd_reproduce(args: argparse.Namespace) -> int:
    """``ringnav reproduce``."""
    from ringnav.core.progress import echo, progress_bar
    from ringnav.io.outdir import checked_out
    from ringnav.reports.reproduce import reproduce

    t0 = time.perf_counter()
    log = (lambda s: None) if args.quiet else echo
    with (
        checked_out(args.out),
        progress_bar("reproduce", unit="scenarios", enabled=not args.quiet) as progress,
    ):
        results = reproduce(Path(args.out), overrides=args.set or [], log=log, progress=progress)
    if not args.quiet:
        print(f"reproduced {len(results)} scenarios in {time.perf_counter() - t0:.1f} s")
    return 0 if all(r.trajectory.ok for r in results.values()) else 1


def cmd_benchmark(args: argparse.Namespace) -> int:
    """``ringnav benchmark``: :func:`ringnav.benchmark.benchmark`."""
    from ringnav.benchmark import METHODS, benchmark, method_named
    from ringnav.benchmark.scenario import benchmark_inputs, benchmark_scenario
    from ringnav.core.progress import echo, progress_bar
    from ringnav.io.outdir import checked_out
    from ringnav.scenarios.loader import parse_assignment

    methods = (
        [method_named(n.strip()) for n in args.methods.split(",")] if args.methods else METHODS
    )
    t0 = time.perf_counter()
    log = (lambda s: None) if args.quiet else echo
    if args.plant == "mujoco":
        require_extra("mujoco", "physics", field="--plant")  # the option that asked for it
    sc = benchmark_scenario(args.plant, args.disturbance)
    sc = sc.with_overrides(dict(parse_assignment(text) for text in args.set or []))
    setup, config = benchmark_inputs(sc)  # a key the benchmark does not model: refused here
    with (
        checked_out(args.out),
        progress_bar("benchmark", unit="runs", enabled=not args.quiet) as progress,
    ):
        benchmark(
            Path(args.out),
            setup=setup,
            config=config,
            methods=methods,
            figures=not args.no_figures,
            log=log,
            progress=progress,
            scenario=sc.values,
        )
    log(f"benchmark done in {time.perf_counter() - t0:.1f} s; wrote {args.out}/summary.md")
    return 0


def cmd_explore(args: argparse.Namespace) -> int:
    """``ringnav explore``."""
    from ringnav.explore.serve import explore

    return explore(
        args.scenario, port=args.port, address=args.address, open_browser=not args.no_browser
    )


def cmd_scenarios(args: argparse.Namespace) -> int:
    """``ringnav scenarios``."""
    from ringnav.scenarios.loader import bundled_names, load_scenario
    from ringnav.scenarios.schema import REQUIRED, SCHEMA

    if args.engines:
        from ringnav.scenarios.engines import coverage_table

        print(coverage_table(), end="")
        return 0
    if args.keys:
        for section, keys in SCHEMA.items():
            for name, key in keys.items():
                default = "(required)" if key.default is REQUIRED else repr(key.default)
                choices = f" {{{', '.join(key.choices)}}}" if key.choices else ""
                print(f"{section}.{name:<14} {key.kind}{choices}  default {default}  {key.doc}")
        return 0
    names = bundled_names()
    width = max(len(n) for n in names)
    for name in names:
        print(f"{name:<{width}}  {load_scenario(name).get('scenario.description', '')}")
    return 0


class _MethodsAction(argparse.Action):
    """``--methods``: the value, or with ``list`` every method with its line, then exit."""

    def __call__(
        self,
        parser: argparse.ArgumentParser,
        namespace: argparse.Namespace,
        values: Any,
        option_string: str | None = None,
    ) -> None:
        if values != "list":
            setattr(namespace, self.dest, values)
            return
        from ringnav.benchmark import METHODS

        width = max(len(m.name) for m in METHODS)
        sys.stdout.write("".join(f"{m.name:<{width}}  {m.label}\n" for m in METHODS))
        parser.exit(0)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every subcommand."""
    p = argparse.ArgumentParser(prog="ringnav")  # description and examples: cli_help
    p.add_argument("--version", action="version", version=f"ringnav {__version__}")
    _add_verbose(p, default=0)
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    _add_run(sub)
    _add_animate(sub)
    _add_reproduce(sub)
    _add_benchmark(sub)
    _add_scenarios(sub)
    _add_explore(sub)
    from ringnav.cli.sweep import add_commands as add_sweep_commands

    add_sweep_commands(sub)

    from ringnav.cli.ros2 import add_commands as add_ros2_commands

    add_ros2_commands(sub)

    from ringnav.cli.learn import add_commands as add_learn_commands

    add_learn_commands(sub)

    for name, (help_text, (configure, handler)) in EXTRA_COMMANDS.items():
        sp = sub.add_parser(name, help=help_text)
        configure(sp)
        sp.set_defaults(handler=handler)
    for command in sub.choices.values():  # `ringnav run -v ...` as well as `ringnav -v run ...`
        _add_verbose(command, default=argparse.SUPPRESS)
    document(p, sub)
    return p


def add_set_option(p: argparse.ArgumentParser, help: str) -> None:
    """The repeatable ``--set KEY=VALUE`` of a subcommand, described by ``help``."""
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help=help)


def _add_run(sub: Any) -> None:
    """Add ``ringnav run`` to the subcommands ``sub``."""
    r = sub.add_parser("run", help="simulate one scenario and write its outputs")
    r.add_argument(
        "scenario", help="bundled scenario name (see `ringnav scenarios`) or a .toml path"
    )
    add_set_option(
        r,
        "override a scenario key, e.g. --set controller.ks=3 (repeatable)",
    )
    r.add_argument("--out", required=True, help="output folder")
    r.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    r.add_argument("--quiet", action="store_true", help="print nothing on success")
    r.add_argument(
        "--bag", metavar="DIR", help=f"also write a ROS 2 bag (MCAP) into DIR (needs {_ROS})"
    )
    opt.add(
        r,
        opt.BAG_RATE,
        "publish rate of the bag, Hz (default 100; 0 = every control sample)",
        default=100.0,
        metavar="HZ",
    )
    r.add_argument(
        "--bag-twist-stamped",
        action="store_true",
        help="write /cmd_vel as geometry_msgs/TwistStamped (diff_drive_controller since Jazzy)",
    )
    r.add_argument("--animate", action="store_true", help="also write OUT/animation.gif")
    r.add_argument(
        "--format",
        default="csv",
        metavar="FMT",
        help="time series format: csv (default), parquet (needs ringnav[sweep]) or csv,parquet",
    )
    r.set_defaults(handler=cmd_run)


def _add_animate(sub: Any) -> None:
    """Add ``ringnav animate`` to the subcommands ``sub``."""
    an = sub.add_parser("animate", help="write a GIF of a run folder written by `ringnav run`")
    an.add_argument(
        "run_dir", help="folder with timeseries.csv or timeseries.parquet (and scenario.json)"
    )
    an.add_argument("--out", help="GIF path (default RUN_DIR/animation.gif, -mujoco.gif)")
    opt.add(an, opt.FPS, "frames per second (default 20)", default=20.0)
    opt.add(an, opt.MAX_FRAMES, "frame cap (default 200)", default=200)
    opt.add(an, opt.GIF_DURATION, "GIF length, s (default: real time, capped)")
    opt.add(an, opt.TRAIL, "seconds of trail drawn (default: all)")
    an.add_argument(
        "--renderer",
        choices=("matplotlib", "mujoco"),
        default="matplotlib",
        help="matplotlib (default) or MuJoCo's renderer (needs ringnav[physics] and headless GL)",
    )
    an.add_argument("--quiet", action="store_true", help="print nothing on success")
    an.set_defaults(handler=cmd_animate)


def _add_reproduce(sub: Any) -> None:
    """Add ``ringnav reproduce`` to the subcommands ``sub``."""
    rp = sub.add_parser(
        "reproduce", help="reproduce the paper's figures into a folder with a report"
    )
    rp.add_argument("--out", required=True, help="output folder")
    add_set_option(
        rp,
        "override a key in every scenario, e.g. --set sim.t_final=2 for a smoke run",
    )
    rp.add_argument("--quiet", action="store_true", help="print nothing on success")
    rp.set_defaults(handler=cmd_reproduce)


def _add_benchmark(sub: Any) -> None:
    """Add ``ringnav benchmark`` to the subcommands ``sub``."""
    b = sub.add_parser("benchmark", help="compare ring-entry methods under the same robot limits")
    b.add_argument("--out", required=True, help="output folder")
    b.add_argument(
        "--plant",
        choices=("kinematic", "mujoco"),
        default="kinematic",
        help="robot model (default: kinematic unicycle)",
    )
    b.add_argument(
        "--disturbance",
        choices=("none", "fig3"),
        default="none",
        help="matched disturbance for every run: none, or the paper's Fig. 3 sinusoids",
    )
    b.add_argument(
        "--methods",
        action=_MethodsAction,
        metavar="NAME[,NAME...]|list",
        help="comma-separated subset of the methods (default: all); `list` prints them",
    )
    add_set_option(
        b,
        "change the set-up through a scenario key, e.g. --set controller.observer_gain=1 "
        "(repeatable; `ringnav scenarios --engines` shows the keys the benchmark models)",
    )
    b.add_argument("--no-figures", action="store_true", help="skip the PNG plots")
    b.add_argument("--quiet", action="store_true", help="print nothing on success")
    b.set_defaults(handler=cmd_benchmark)


def _add_scenarios(sub: Any) -> None:
    """Add ``ringnav scenarios`` to the subcommands ``sub``."""
    s = sub.add_parser("scenarios", help="list the bundled scenarios")
    s.add_argument("--keys", action="store_true", help="list every scenario key instead")
    s.add_argument(
        "--engines",
        action="store_true",
        help="which engine models which key (a markdown table; docs/ENGINES.md)",
    )
    s.set_defaults(handler=cmd_scenarios)


def _add_explore(sub: Any) -> None:
    """Add ``ringnav explore`` to the subcommands ``sub``."""
    ex = sub.add_parser(
        "explore", help="serve an interactive page: drag the start, change values, see the run"
    )
    ex.add_argument(
        "scenario", nargs="?", default="fig2", help="bundled name or .toml path (default fig2)"
    )
    opt.add(ex, opt.EXPLORE_PORT, "port to listen on (default 5006; 0 = any free)", default=5006)
    opt.add(
        ex,
        opt.EXPLORE_ADDRESS,
        "IPv4 address or host name to listen on (default 127.0.0.1)",
        default="127.0.0.1",
    )
    ex.add_argument("--no-browser", action="store_true", help="do not open a browser")
    ex.set_defaults(handler=cmd_explore)


def _add_verbose(parser: argparse.ArgumentParser, default: Any) -> None:
    parser.add_argument(
        "-v",
        "--verbose",
        action="count",
        default=default,
        help="log what the library decides (engine, refused keys, sweep chunks, outputs) "
        "to stderr; -vv also logs the details (limits checked, staging); --quiet wins",
    )


@contextmanager
def _logging(verbosity: int) -> Iterator[None]:
    """Send the ``ringnav`` loggers to stderr for ``-v`` (INFO) or ``-vv`` (DEBUG)."""
    from ringnav.core.progress import log_handler

    handler = log_handler(verbosity)
    if handler is None:
        yield
        return
    root = logging.getLogger("ringnav")
    level = root.level
    root.addHandler(handler)
    root.setLevel(handler.level)
    try:
        yield
    finally:
        root.removeHandler(handler)
        root.setLevel(level)


def _os_error(exc: OSError) -> int:
    from ringnav.io.outdir import describe_os_error

    print(f"ringnav: error: {describe_os_error(exc)}", file=sys.stderr)
    return EXIT_USAGE


def _reader_left(stream: TextIO) -> bool:
    """True when ``stream`` is a pipe whose reading end is closed."""
    import select

    try:
        poll = select.poll()
        poll.register(stream.fileno(), select.POLLERR)
        return any(event & select.POLLERR for _, event in poll.poll(0))
    except (OSError, ValueError, AttributeError):
        return False


def _parse(parser: argparse.ArgumentParser, argv: Sequence[str] | None) -> argparse.Namespace:
    """``parse_args``; what ``--help`` or ``--methods list`` printed is flushed here.

    So a reader that left (``ringnav study --help | head -1``) is a
    :class:`BrokenPipeError` that :func:`main` handles, not one at exit. A value
    that an option's check refuses (:mod:`ringnav.drivers.options`) is its
    :class:`ConfigError`.
    """
    try:
        return parser.parse_args(argv)
    except opt.Refused as exc:  # a value an option's check refused: its one line
        raise exc.error from None
    except SystemExit:
        sys.stdout.flush()
        raise


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``ringnav`` console script."""
    parser = build_parser()
    try:
        args = _parse(parser, argv)
        # --quiet wins over -v: no progress, no log lines; errors still reach stderr.
        with _logging(0 if getattr(args, "quiet", False) else args.verbose):
            code: int = args.handler(args)
        sys.stdout.flush()  # a reader that left (`| head`) shows up here, not at exit
    except BrokenPipeError as exc:
        if not _reader_left(sys.stdout):
            return _os_error(exc)  # another pipe (a worker's socket): a real fault
        # `ringnav scenarios --keys | head`: the reader of our output left; say no more.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0
    except MissingExtraError as exc:
        print(f"ringnav: error: {exc}", file=sys.stderr)
        return EXIT_MISSING_EXTRA
    except ConfigError as exc:
        print(f"ringnav: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except OSError as exc:
        return _os_error(exc)
    except KeyboardInterrupt:
        # a progress bar was closed on its way out (ringnav.core.progress): the line is free
        print("ringnav: interrupted", file=sys.stderr)
        return 130
    return code


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
