"""The ``ringnav sweep`` and ``ringnav study`` subcommands (hooked into :mod:`ringnav.cli`)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import ringnav.drivers.options as opt
from ringnav.core.errors import ConfigError
from ringnav.io.outdir import checked_out

BACKEND_HELP = "batch kernel: auto (default; numba when installed), numba or numpy"

#: Every study of ``ringnav study``, with the line its help shows.
STUDIES = {
    "entry-map": "starts on a 41 x 41 grid: errors, inputs, time to ring (VdP vs circle)",
    "disturbance-bound": "measured ultimate bound against the residual set (34), D = 0..1.5 ks",
    "gains": "metrics when one of k1, k2, k3, ks is scaled from 1/4 to 4",
    "faults": "robot replica under dropouts, latency, drift, slip, stalls (needs physics)",
    "fleet": "10^4 seeded fleet episodes per N in 2, 5, 10, 20, 50: collisions, spacing",
    "fleet-baselines": "fleet-splay, fleet-merge: ours vs 4 baselines, same starts and limits",
}


def configure_sweep(p: argparse.ArgumentParser) -> None:
    """Arguments of ``ringnav sweep``."""
    p.add_argument(
        "spec", nargs="?", help="sweep spec (.toml): base scenario, [grid] and/or [random] fields"
    )
    p.add_argument("--example", metavar="NAME", help="run a shipped example spec instead")
    p.add_argument("--examples", action="store_true", help="list the example specs and exit")
    p.add_argument("--out", help="output folder (a rerun resumes it); required to run")
    _add_dask_options(p, "")
    p.add_argument(
        "--backend", default="auto", choices=("auto", "numba", "numpy"), help=BACKEND_HELP
    )
    opt.add(p, opt.REPLAY, "print the `ringnav run` command of a run and exit", metavar="ROW")
    p.add_argument("--quiet", action="store_true", help="no progress bar or summary")


def cmd_sweep(args: argparse.Namespace) -> int:
    """``ringnav sweep``."""
    from ringnav.core.progress import progress_bar
    from ringnav.sweep.execute import run_sweep
    from ringnav.sweep.spec import example_listing, load_example, load_spec, replay_command

    if args.examples:
        print(example_listing(), end="")
        return 0
    if (args.spec is None) == (args.example is None):
        given = "both" if args.spec else "neither"
        raise ConfigError("spec", f"give a spec file or --example NAME, got {given}")
    spec = load_example(args.example) if args.example else load_spec(args.spec)
    if args.out is None:
        raise ConfigError("--out", "is required (the output folder)")
    out = Path(args.out)
    if args.replay is not None:
        if not 0 <= args.replay < spec.size:
            raise ConfigError(
                "--replay", f"must be a run index in 0..{spec.size - 1}, got {args.replay}"
            )
        cols, seeds = spec.rows(args.replay, args.replay + 1)
        row = {k: v[0] for k, v in cols.items()}
        print(replay_command(spec, row, int(seeds[0]), out=str(out / f"run-{args.replay}")))
        return 0
    log = (lambda s: None) if args.quiet else (lambda s: print(s, file=sys.stderr))
    with progress_bar("sweep", unit="chunks", enabled=not args.quiet) as progress:
        path = run_sweep(
            spec,
            out,
            workers=args.workers,
            scheduler=args.scheduler,
            backend=args.backend,
            progress=progress,
            log=log,
        )
    if not args.quiet:
        import pyarrow.compute as pc
        import pyarrow.parquet as pq

        status = pq.read_table(path, columns=["status"]).column("status")
        counts = sorted((d["values"], d["counts"]) for d in pc.value_counts(status).to_pylist())
        shown = ", ".join(f"{v} {k}" for k, v in counts)
        print(
            f"{spec.size} runs ({shown}); wrote {path}"
            + (" and results.nc" if spec.pure_grid else "")
        )
    return 0


def configure_study(p: argparse.ArgumentParser) -> None:
    """Arguments of ``ringnav study``."""
    p.add_argument("name", choices=tuple(STUDIES), help="which study (see studies above)")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--quick", action="store_true", help="a coarse, short version (smoke test)")
    p.add_argument(
        "--backend", default="auto", choices=("auto", "numba", "numpy"), help=BACKEND_HELP
    )
    p.add_argument("--quiet", action="store_true", help="print nothing on success")
    p.add_argument(
        "--base",
        help="faults: robot-replica scenario (default exp6); fleet: fleet scenario "
        "(default fleet-study)",
    )
    opt.add(p, opt.T_FINAL, "faults only: seconds per run (default 20)", default=20.0)
    opt.add(
        p,
        opt.EPISODES,
        "fleet only: seeded episodes per fleet size (default 10000; --quick 20)",
    )
    p.add_argument(
        "--n",
        default=None,
        metavar="N,N,...",
        help="fleet only: the fleet sizes (default 2,5,10,20,50)",
    )
    _add_dask_options(p, "fleet only: ")


def _add_dask_options(p: argparse.ArgumentParser, scope: str) -> None:
    """``--workers`` and ``--scheduler``; ``scope`` starts their help (``"fleet only: "``)."""
    opt.add(
        p,
        opt.WORKERS,
        f"{scope}1: in-process (default); N > 1: a Dask LocalCluster of N worker processes",
        default=1,
    )
    opt.add(p, opt.SCHEDULER, f"{scope}run on an existing Dask scheduler", metavar="ADDRESS")


def cmd_faults(args: argparse.Namespace) -> int:
    """``ringnav study faults``: the robot replica under each fault at three severities."""
    from ringnav.core.progress import echo, progress_bar
    from ringnav.scenarios.loader import load_scenario
    from ringnav.studies.faults import run_fault_study, write_fault_study

    base = load_scenario(args.base or "exp6")
    if base["plant.kind"] == "ideal":
        raise ConfigError("--base", f"{args.base!r} has plant.kind = 'ideal'; faults need a robot")
    log = (lambda s: None) if args.quiet else echo
    # --quick: a smoke version with 8 s runs (faults start at t = 6 s)
    t_final = min(args.t_final, 8.0) if args.quick else args.t_final
    options = {"base": args.base or "exp6", "t_final": t_final, "quick": args.quick}
    with checked_out(args.out), progress_bar("faults", unit="runs", enabled=not args.quiet) as bar:
        rows = run_fault_study(base, t_final=t_final, log=log, progress=bar)
        paths = write_fault_study(rows, Path(args.out), options=options)
    log(f"wrote {', '.join(str(p) for p in paths)}")
    return 0


def _sizes(text: str | None) -> tuple[int, ...]:
    from ringnav.studies.fleet import SIZES

    if text is None:
        return SIZES
    try:
        sizes = tuple(int(v) for v in text.split(",") if v.strip())
    except ValueError:
        sizes = ()
    if not sizes or any(n < 1 for n in sizes):
        raise ConfigError("--n", f"must be fleet sizes >= 1 separated by commas, got {text!r}")
    return sizes


def cmd_fleet(args: argparse.Namespace) -> int:
    """``ringnav study fleet``: seeded episodes of the compiled fleet kernel per fleet size."""
    from ringnav.core.progress import progress_bar
    from ringnav.studies.fleet import BASE as FLEET_BASE
    from ringnav.studies.fleet import EPISODES, run_study

    episodes = args.episodes if args.episodes is not None else (20 if args.quick else EPISODES)
    sizes = _sizes(args.n)
    log = (lambda s: None) if args.quiet else (lambda s: print(s, file=sys.stderr))
    with checked_out(args.out), progress_bar("fleet", unit="chunks", enabled=not args.quiet) as bar:
        written = run_study(
            Path(args.out), episodes=episodes, sizes=sizes, base=args.base or FLEET_BASE,
            workers=args.workers, scheduler=args.scheduler, backend=args.backend,
            progress=bar, log=log,
        )  # fmt: skip
    if not args.quiet:
        print(Path(written[-1]).read_text("utf-8"), end="")
        print(f"wrote {', '.join(str(p) for p in written)}")
    return 0


def cmd_study(args: argparse.Namespace) -> int:
    """``ringnav study``."""
    import importlib

    if args.name == "faults":
        return cmd_faults(args)
    if args.name == "fleet":
        return cmd_fleet(args)
    from ringnav.core.progress import echo, progress_bar
    from ringnav.studies.tables import StudyRun

    module = importlib.import_module(f"ringnav.studies.{args.name.replace('-', '_')}")
    log = (lambda s: None) if args.quiet else echo
    with checked_out(args.out), progress_bar(args.name, unit="runs", enabled=not args.quiet) as bar:
        run = StudyRun(
            out=Path(args.out), quick=args.quick, backend=args.backend, log=log, progress=bar
        )
        written = module.run_study(run)
    if not args.quiet:
        print(f"wrote {len(written)} files into {args.out}/")
    return 0


def add_commands(sub: argparse._SubParsersAction) -> None:
    """Add ``sweep`` and ``study`` to the ``ringnav`` parser."""
    s = sub.add_parser("sweep", help="run a parameter sweep (grid / random) into a Parquet table")
    configure_sweep(s)
    s.set_defaults(handler=cmd_sweep)
    t = sub.add_parser("study", help=f"run a bundled study ({', '.join(STUDIES)})")
    configure_study(t)
    t.set_defaults(handler=cmd_study)
