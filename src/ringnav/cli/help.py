"""What ``ringnav COMMAND --help`` says beyond the options: a description and examples.

:func:`document` gives every subparser its text from :data:`COMMANDS` after
the parser is built, so a subcommand's options stay where they are defined
(:mod:`ringnav.cli`, :mod:`ringnav.cli.sweep`). Every example line is run
or parsed by ``tests/test_cli_help.py``: keep them commands that work from a
checkout of the repository.
"""

from __future__ import annotations

import argparse

from ringnav.cli.sweep import STUDIES

#: The formatter of every help page: descriptions and examples are printed as written.
Formatter = argparse.RawDescriptionHelpFormatter

MAIN = """\
Enter and circulate on a ring by tracking a modified Van der Pol reference.

`ringnav COMMAND --help` describes a command and shows examples. Global
options go before the command (`ringnav -v run fig2 --out out/fig2`).
Exit status: 0 ok, 1 a run diverged, 2 bad input or refused, 130 interrupted."""

MAIN_EXAMPLES = """\
  ringnav scenarios
  ringnav run fig2 --out out/fig2
  ringnav -v run fig3 --set controller.sign=implicit --out out/fig3-implicit
  ringnav reproduce --out results"""

_STUDY_LINES = "\n".join(f"  {name:<18} {line}" for name, line in STUDIES.items())

#: name -> (description, example lines); the examples are shown under "examples:".
COMMANDS: dict[str, tuple[str, str]] = {
    "run": (
        """\
Simulate one scenario and write its outputs into OUT: timeseries.csv (one row
per control sample), metrics.json, scenario.json (every resolved key, for
replay) and the paper's figures as PNGs. The scenario is a bundled name (listed
by `ringnav scenarios`) or a .toml file; --set overrides any key that
`ringnav scenarios --keys` lists. A key the engine does not model is refused
before the run (`ringnav scenarios --engines`). Exits 1 when the run diverges
(the outputs are still written).""",
        """\
  ringnav run fig2 --out out/fig2
  ringnav run fig3 --set controller.ks=3 --set sim.dt=0.002 --out out/fig3-ks3
  ringnav run fig3 --set controller.sign=implicit --set sim.dt=0.01 --out out/fig3-implicit
  ringnav run fig2 --set sim.method=filippov --out out/fig2-filippov
  ringnav run fig2 --set reference.v_max=2.4 --set reference.omega_max=3 --out out/fig2-gov
  ringnav run fig2 --out out/fig2-anim --no-figures --animate
  ringnav run fig2 --out out/fig2-bag --bag out/fig2-bag/bag    # needs ringnav[ros]""",
    ),
    "animate": (
        """\
Write a GIF of a run folder that `ringnav run` wrote (its timeseries.csv and
scenario.json): the robot, its trail, the reference and the ring, seen from
above. The default length is the run's own duration, capped by --max-frames.""",
        """\
  ringnav run fig2 --set sim.t_final=5 --out out/fig2-short --no-figures
  ringnav animate out/fig2-short
  ringnav animate out/fig2-short --fps 10 --trail 2 --out out/fig2-short/trail.gif""",
    ),
    "reproduce": (
        """\
Run every bundled scenario that reproduces a figure of the paper (Figs. 1-4,
the fair circle baseline, the Section 6 experiment on the MuJoCo replica) into
OUT, one folder each, plus the Fig. 4 circle phase scan, and write
OUT/report.md with the paper's numbers beside ours. --set applies to every
scenario (a short sim.t_final makes a smoke run). Exits 1 when a run diverges.""",
        """\
  ringnav reproduce --out results
  ringnav reproduce --out out/smoke --set sim.t_final=2""",
    ),
    "benchmark": (
        """\
Compare ring-entry methods under the same robot limits: the paper's sliding-mode
tracking of the VdP reference (with and without a speed governor) against the
paper's circle, a fair circle, Kanayama's law, guiding-vector-field path
following and pure pursuit, from 72 starts. Writes CSV and markdown tables and
overlaid trajectory plots into OUT (docs/BENCHMARKS.md). `--methods list`
prints every method with one line. `--set KEY=VALUE` changes the ring, the
oscillator, the governor, the law (gains, sign, observer), the disturbance or
sim.t_final / sim.dt; any other key is refused before anything runs
(docs/ENGINES.md).""",
        """\
  ringnav benchmark --methods list
  ringnav benchmark --out results/benchmark
  ringnav benchmark --out out/bench --methods gvf,smc-vdp-gov --no-figures
  ringnav benchmark --out out/bench-d --disturbance fig3
  ringnav benchmark --out out/bench-o --set controller.observer_gain=1 --disturbance fig3
  ringnav benchmark --out out/bench-robot --plant mujoco    # needs ringnav[physics]""",
    ),
    "scenarios": (
        """\
List the bundled scenarios with one line each; --keys lists every scenario
key (section.key, type, choices, default, unit and meaning), --engines which
engine models which key (a markdown table, as in docs/ENGINES.md).""",
        """\
  ringnav scenarios
  ringnav scenarios --keys
  ringnav scenarios --engines""",
    ),
    "explore": (
        """\
Serve an interactive page on this machine (127.0.0.1; the URL is printed) and
open it in the browser where one exists: drag the robot's start and turn its
heading, change the reference, the gains, the sign mode, dt, the governor or
the disturbance, and every change is run by the library call behind
`ringnav run`. Overlays the baselines from the same start and an entry map
(batch engine); "export" downloads the scenario shown as TOML. Ctrl-C stops
the server (status 0). Needs ringnav[explore]; docs/EXPLORER.md.""",
        """\
  ringnav explore                                  # fig2 on port 5006
  ringnav explore fig3 --port 8000 --no-browser    # needs ringnav[explore]""",
    ),
    "sweep": (
        """\
Run a parameter sweep: a base scenario and [grid] and/or [random] fields (a
TOML spec; docs/BATCH.md), chunk by chunk into OUT/results.parquet (and
results.nc for pure grids), on the batch engine, in-process or on Dask. A
rerun of the same command resumes: verified chunks are kept. --replay ROW
prints the `ringnav run` command that reproduces one row. Needs ringnav[sweep].""",
        """\
  ringnav sweep --examples
  ringnav sweep --example starts --out results/sweep-starts
  ringnav sweep --example starts --out results/sweep-starts --replay 100
  ringnav sweep --example sign-dt --out out/sign-dt --workers 2""",
    ),
    "study": (
        f"""\
Run a bundled multi-run study into OUT (CSV tables and figures; docs/BATCH.md).
--quick runs a coarse, short version (a smoke test). `fleet` runs through the
sweep machinery (OUT/sweep; a rerun resumes; --workers or --scheduler send its
chunks to Dask) and writes fleet_study.csv and fleet_study.md (docs/FLEET.md).

studies:
{_STUDY_LINES}""",
        """\
  ringnav study entry-map --out results/entry-map
  ringnav study gains --out out/gains --quick
  ringnav study disturbance-bound --out out/bound --quick --backend numpy
  ringnav study faults --out out/faults --quick    # needs ringnav[physics]
  ringnav study fleet --out out/fleet               # 5 x 10^4 episodes (docs/FLEET.md)
  ringnav study fleet --out out/fleet --episodes 200 --n 2,5 --scheduler tcp://host:8786
  ringnav study fleet-baselines --out out/fleet-baselines --quick""",
    ),
    "ros2": (
        """\
Run SCENARIO's controller as a live ROS 2 node: it subscribes to
nav_msgs/Odometry (/odom), runs the runtime loop (the scenario's limits and the
cmd_vel_timeout watchdog) at the scenario's control rate, and publishes
geometry_msgs/TwistStamped on /cmd_vel (--twist for Twist), the reference
(/reference/pose, /reference/path), /tracking_error and /diagnostics. Without
fresh odometry it publishes zero commands. It speaks rmw_zenoh's wire format
over eclipse-zenoh (no ROS install needed; with rclpy importable, --transport
auto uses it). docs/ROS2.md has the wire contract and how to check it with
`ros2 topic list`. Needs ringnav[ros2].""",
        """\
  ringnav ros2 exp6-matched          # needs ringnav[ros2], and a router on tcp/localhost:7447
  ringnav ros2 exp6 --set plant.kind=kinematic --listen tcp/127.0.0.1:7450""",
    ),
    "ros2-robot": (
        """\
Serve SCENARIO's simulated robot (the kinematic unicycle or the MuJoCo replica
of Section 6) over ROS 2, as Gazebo with ros2_control would: it publishes /odom
(the on-board estimate with its covariance), /imu (the raw gyro),
/joint_states, /tf and /ground_truth/odom, and drives the wheels from /cmd_vel,
stopping them when the newest command is older than --cmd-vel-timeout. Needs
ringnav[ros2] (and ringnav[physics] for the MuJoCo replica).""",
        """\
  ringnav ros2-robot exp6-matched    # needs ringnav[ros2], and a router on tcp/localhost:7447
  ringnav ros2-robot exp6 --set plant.kind=kinematic --connect tcp/127.0.0.1:7450""",
    ),
    "learn": (
        """\
Train a PPO residual policy on top of the paper's law (stable-baselines3 on CPU
torch, one thread), seeded and reproducible, on the Gymnasium env
ringnav/RingEntry-v0 of TASK. Writes into OUT: policy.npz (the policy as numpy
arrays: ringnav.learn.Policy runs it without torch), train.csv (one row per
rollout), eval.json and eval.png (the policy and the law alone on held-out
seeds, and whether the law's bound (33)-(34) survives the residual).
docs/LEARNING.md reports the shipped policy's result. Needs ringnav[learn].
--compare trains nothing: it runs the shipped policy, the law alone and every
method of ringnav benchmark from the same held-out starts and prints their ring
errors (and writes OUT/compare.json with --out); it needs ringnav[envs] only.""",
        """\
  ringnav learn fig3-coarse --out out/learn --steps 400000 --seed 0    # needs ringnav[learn]
  ringnav learn fig3-coarse --out out/learn-smoke --steps 2048 --eval-seeds 8
  ringnav learn fig3-coarse --compare --eval-seeds 256""",
    ),
}


def epilog(examples: str) -> str:
    """The text after the options: the examples."""
    return f"examples:\n{examples}"


def example_lines(examples: str) -> list[str]:
    """The commands of an example block, without the trailing ``# comments``."""
    return [line.split("    #")[0].strip() for line in examples.splitlines() if line.strip()]


def document(parser: argparse.ArgumentParser, commands: argparse._SubParsersAction) -> None:
    """Give ``parser`` and each subcommand of :data:`COMMANDS` its description and examples."""
    parser.description, parser.epilog, parser.formatter_class = (
        MAIN,
        epilog(MAIN_EXAMPLES),
        Formatter,
    )
    for name, sub in commands.choices.items():
        if name in COMMANDS:
            description, examples = COMMANDS[name]
            sub.description, sub.epilog, sub.formatter_class = (
                description,
                epilog(examples),
                Formatter,
            )
