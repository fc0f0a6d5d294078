"""The ``ringnav learn`` subcommand (parsing; training: :func:`ringnav.learn.train.train`)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING

import ringnav.drivers.options as opt
from ringnav.core.errors import ConfigError, require_extra

if TYPE_CHECKING:
    from ringnav.learn.tasks import Task


def configure_learn(p: argparse.ArgumentParser) -> None:
    """Arguments of ``ringnav learn``."""
    from ringnav.learn.tasks import TASKS

    p.add_argument("task", help=f"the task: {', '.join(TASKS)}")
    p.add_argument("--out", help="output folder (policy.npz, train.csv, eval.*; compare.json)")
    opt.add(p, opt.LEARN_STEPS, "environment steps in all (default 300000)", default=300_000)
    opt.add(p, opt.LEARN_SEED, "seed of the training (default 0)", default=0)
    opt.add(p, opt.LEARN_ENVS, "environments side by side (default 8)", default=8)
    opt.add(p, opt.EVAL_SEEDS, "held-out evaluation episodes (default 256)", default=256)
    p.add_argument(
        "--compare",
        action="store_true",
        help="no training: the shipped policy, the law alone and the benchmark's baselines "
        "on --eval-seeds held-out starts (docs/LEARNING.md)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar or summary")


def cmd_learn(args: argparse.Namespace) -> int:
    """``ringnav learn``."""
    from ringnav.core.progress import progress_bar
    from ringnav.io.outdir import checked_out
    from ringnav.learn.tasks import task_for

    task = task_for(args.task)
    if args.compare:
        return _compare(task, args)
    if args.out is None:
        raise ConfigError("--out", "is required to train (or give --compare)")
    require_extra("stable_baselines3", "learn", feature="ringnav learn")
    require_extra("torch", "learn", feature="ringnav learn")
    from ringnav.learn.train import TrainConfig, train

    config = TrainConfig(
        steps=int(args.steps), seed=int(args.seed), envs=int(args.envs),
        eval_seeds=int(args.eval_seeds),
    )  # fmt: skip
    out = Path(args.out)
    with checked_out(args.out), progress_bar(task.name, unit="steps", enabled=not args.quiet) as p:
        report = train(task, out, config, progress=p)
    if not args.quiet:
        a, b = report["learned"], report["law"]
        print(
            f"{task.name}: tracking RMS {a['tracking_rms_mean']:.4g} m (law alone "
            f"{b['tracking_rms_mean']:.4g} m, {100 * report['tracking_rms_change']:+.1f} %), "
            f"return {a['return_mean']:.4g} ({b['return_mean']:.4g}) on {a['episodes']} "
            f"held-out seeds; guarantee holds: {report['guarantee']['guarantee_holds']}"
        )
        print(f"wrote {out}/")
    if args.verbose:
        print(json.dumps(report, indent=2), file=sys.stderr)
    return 0


def _compare(task: Task, args: argparse.Namespace) -> int:
    """``ringnav learn TASK --compare`` (:func:`ringnav.learn.compare.compare`)."""
    require_extra("gymnasium", "envs", feature="ringnav learn --compare")
    from ringnav.learn import Policy, held_out_seeds
    from ringnav.learn.compare import compare, table

    seeds = held_out_seeds(int(args.eval_seeds))
    rows = compare(Policy.shipped(task.name), task, seeds)
    if args.out is not None:
        from ringnav.io.outdir import checked_out

        with checked_out(args.out):
            out = Path(args.out)
            out.mkdir(parents=True, exist_ok=True)
            text = json.dumps([r.to_dict() for r in rows], indent=2)
            (out / "compare.json").write_text(text + "\n")
    if not args.quiet:
        print(f"{task.name}: {len(seeds)} held-out starts")
        print(table(rows))
    return 0


def add_commands(sub: argparse._SubParsersAction) -> None:
    """Add ``learn`` to the ``ringnav`` parser."""
    p = sub.add_parser("learn", help="train a PPO residual on the law (needs ringnav[learn])")
    configure_learn(p)
    p.set_defaults(handler=cmd_learn)
