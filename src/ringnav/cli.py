"""The ``ringnav`` command line: a thin layer over the library.

Every command is one library call: ``run`` is :func:`ringnav.runner.run` plus
:func:`ringnav.runner.write_outputs`, ``reproduce`` is
:func:`ringnav.reproduce.reproduce`. Bad input exits with status 2 and one line
naming the field and what is allowed.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from ringnav import __version__
from ringnav.errors import ConfigError

EXIT_USAGE = 2

#: Subcommands contributed by other modules: name -> (configure parser, handler).
Command = tuple[Callable[[argparse.ArgumentParser], None], Callable[[argparse.Namespace], int]]
EXTRA_COMMANDS: dict[str, tuple[str, Command]] = {}


def _progress_printer(label: str) -> Callable[[int, int], None]:
    stream = sys.stderr
    tty = stream.isatty()
    state = {"last": -1, "t0": time.perf_counter()}

    def show(done: int, total: int) -> None:
        pct = int(100 * done / max(total, 1))
        if not tty or pct == state["last"]:
            return
        state["last"] = pct
        elapsed = time.perf_counter() - state["t0"]
        eta = elapsed * (total - done) / max(done, 1)
        stream.write(f"\r{label}: {pct:3d}%  eta {eta:5.1f} s")
        if done >= total:
            stream.write("\n")
        stream.flush()

    return show


def cmd_run(args: argparse.Namespace) -> int:
    """``ringnav run``."""
    from ringnav.metrics import jsonable
    from ringnav.runner import run, write_outputs
    from ringnav.scenarios.loader import load_scenario

    sc = load_scenario(args.scenario, args.set or [])
    t0 = time.perf_counter()
    progress = None if args.quiet else _progress_printer(sc.name)
    result = run(sc, progress=progress)
    out = Path(args.out)
    write_outputs(result, out, figures=not args.no_figures)
    if not args.quiet:
        m = jsonable(result.metrics)
        keys = (
            "peak_abs_v",
            "peak_abs_omega",
            "peak_pos_error",
            "time_to_ring",
            "final_radius_error",
        )
        shown = ", ".join(f"{k}={m[k]:.4g}" for k in keys if isinstance(m.get(k), float))
        print(f"{sc.name}: {result.trajectory.status} in {time.perf_counter() - t0:.1f} s; {shown}")
        print(f"wrote {out}/")
    return 0 if result.trajectory.ok else 1


def cmd_reproduce(args: argparse.Namespace) -> int:
    """``ringnav reproduce``."""
    from ringnav.reproduce import reproduce

    t0 = time.perf_counter()
    log = (lambda s: None) if args.quiet else print
    results = reproduce(Path(args.out), overrides=args.set or [], log=log)
    if not args.quiet:
        print(f"reproduced {len(results)} scenarios in {time.perf_counter() - t0:.1f} s")
    return 0 if all(r.trajectory.ok for r in results.values()) else 1


def cmd_scenarios(args: argparse.Namespace) -> int:
    """``ringnav scenarios``."""
    from ringnav.scenarios.loader import bundled_names, load_scenario
    from ringnav.scenarios.schema import REQUIRED, SCHEMA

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


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every subcommand."""
    p = argparse.ArgumentParser(
        prog="ringnav",
        description="Enter and circulate on a ring by tracking a modified Van der Pol reference.",
    )
    p.add_argument("--version", action="version", version=f"ringnav {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    r = sub.add_parser("run", help="simulate one scenario and write its outputs")
    r.add_argument(
        "scenario", help="bundled scenario name (see `ringnav scenarios`) or a .toml path"
    )
    r.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help="override a scenario key, e.g. --set controller.ks=3 (repeatable)",
    )
    r.add_argument("--out", required=True, help="output folder")
    r.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    r.add_argument("--quiet", action="store_true", help="print nothing on success")
    r.set_defaults(handler=cmd_run)

    rp = sub.add_parser(
        "reproduce", help="reproduce the paper's figures into a folder with a report"
    )
    rp.add_argument("--out", required=True, help="output folder")
    rp.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help="override a key in every scenario, e.g. --set sim.t_final=2 for a smoke run",
    )
    rp.add_argument("--quiet", action="store_true", help="print nothing on success")
    rp.set_defaults(handler=cmd_reproduce)

    s = sub.add_parser("scenarios", help="list the bundled scenarios")
    s.add_argument("--keys", action="store_true", help="list every scenario key instead")
    s.set_defaults(handler=cmd_scenarios)

    from ringnav.sweep.commands import add_commands as add_sweep_commands

    add_sweep_commands(sub)

    for name, (help_text, (configure, handler)) in EXTRA_COMMANDS.items():
        sp = sub.add_parser(name, help=help_text)
        configure(sp)
        sp.set_defaults(handler=handler)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``ringnav`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        code: int = args.handler(args)
    except ConfigError as exc:
        print(f"ringnav: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("ringnav: interrupted", file=sys.stderr)
        return 130
    return code


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
