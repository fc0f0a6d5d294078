"""Env-steps/s per core of ``ringnav/RingEntry-v0`` beside highway-env and Gymnasium's CartPole.

Measures in one process, pinned to one core with numba on one thread
(``NUMBA_NUM_THREADS=1``, set here before numba is imported):

- ringnav's vector env, ``gym.make_vec("ringnav/RingEntry-v0", num_envs=N,
  vectorization_mode="vector_entry_point")`` for N = 1, 64, 1024, 8192, and the
  single env ``gym.make("ringnav/RingEntry-v0")`` (default config: fig2, dt = 20 ms,
  sim.max_step = 5 ms, so 4 RK4 steps a control period, residual actions);
- Gymnasium's own ``CartPoleVectorEnv`` at 8192 envs;
- highway-env's ``roundabout-v0`` (one env; not a ringnav dependency: install it with
  ``.venv/bin/python -m pip install highway-env==1.12.1``; skipped with a line if missing).

Every contender gets fixed actions drawn once (uniform in its action space) and
steps ``--seconds`` of CPU time, ``--repeat`` times (the best is kept: the machine is
shared). Autoresets (vector envs) and resets (single envs, when an episode ends) are in
the timing, as in a training loop; the first step (which compiles or loads the
kernel) is not. The rate is env-steps per CPU-second of this process (per core), and
the wall-clock rate beside it.

Then a profile of the vector env's step at 8192 envs (kernel calls only): the env
step at sim.max_step = 20, 5 and 1 ms (1, 4 and 20 RK4 steps a period), one reset of
every env (prepare, init, one sample, observation), and the batch engine's member
and block kernels on the same rows and starts (one sample and the RK4 steps a period,
no state row, no second sample). ``--cold`` also times a cold compile of the env
kernels in a fresh process with an empty numba cache (about 5 minutes and 5 GB).
Writes ``benchmarks/RESULTS-envs.md``. Run from the repository root::

    .venv/bin/python benchmarks/bench_envs.py                 # about 2 minutes
    .venv/bin/python benchmarks/bench_envs.py --cold          # plus the cold compile
"""

from __future__ import annotations

import os

os.environ["NUMBA_NUM_THREADS"] = "1"  # before numba is imported: one core, one thread

import argparse
import importlib.metadata as md
import platform
import subprocess
import sys
import tempfile
import time
import warnings
from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import Any, NamedTuple

import gymnasium as gym
import numpy as np
from gymnasium.envs.classic_control.cartpole import CartPoleVectorEnv

import ringnav.envs  # noqa: F401 (registers ringnav/RingEntry-v0)
from machine import cpu_model, pin_to_one_core
from ringnav.batch import kernel_numba
from ringnav.batch.layout import N_FINAL, N_METRICS
from ringnav.core.provenance import versions
from ringnav.envs import kernel as K
from ringnav.envs.ring import DEFAULT_OVERRIDES, EnvConfig, Episodes, RingEntryVectorEnv

HERE = Path(__file__).resolve().parent
SIZES = (1, 64, 1024, 8192)
PROFILE_N = 8192
MAX_STEPS = (0.02, 0.005, 0.001)
HIGHWAY = "highway-env==1.12.1"

#: The first ``make_vec``, reset and step in a fresh process (prints its seconds).
FIRST_CALL = (
    "import time\n"
    "t0 = time.perf_counter()\n"
    "import numpy as np, gymnasium as gym, ringnav.envs\n"
    "t1 = time.perf_counter()\n"
    "env = gym.make_vec('ringnav/RingEntry-v0', num_envs=4, "
    "vectorization_mode='vector_entry_point')\n"
    "env.reset(seed=0)\n"
    "t2 = time.perf_counter()\n"
    "env.step(np.zeros((4, 2), dtype=np.float32))\n"
    "t3 = time.perf_counter()\n"
    "print(t1 - t0, t2 - t1, t3 - t2)\n"
)


def timed(call: Callable[[], Any], seconds: float, repeat: int) -> tuple[int, float, float]:
    """``(calls, CPU s, wall s)`` of the repetition (of ``repeat``) with the highest
    rate: ``call()`` in a loop until ``seconds`` of this process's CPU time have passed."""
    best = (0, 1.0, 1.0)
    for _ in range(repeat):
        calls, c0, w0 = 0, time.process_time(), time.perf_counter()
        while time.process_time() - c0 < seconds:
            call()
            calls += 1
        c, w = time.process_time() - c0, time.perf_counter() - w0
        if calls / c > best[0] / best[1]:
            best = (calls, c, w)
    return best


def vector_stepper(env: Any, rng: np.random.Generator) -> Callable[[], Any]:
    """One ``env.step`` of a vector env with fixed actions drawn from its space."""
    space = env.action_space
    if isinstance(space, gym.spaces.Box):
        acts = rng.uniform(space.low, space.high).astype(space.dtype)
    else:
        acts = rng.integers(0, 2, size=space.shape).astype(space.dtype)
    return lambda: env.step(acts)


def single_stepper(env: Any, seed: int = 0) -> Callable[[], Any]:
    """One ``env.step`` of a single env with a fixed action drawn from its space, and a
    reset when the episode ends."""
    env.action_space.seed(seed)
    act = env.action_space.sample()

    def one() -> None:
        _, _, term, trunc, _ = env.step(act)
        if term or trunc:
            env.reset()

    return one


def row(name: str, n: int, calls: int, cpu: float, wall: float) -> tuple[str, float]:
    steps = n * calls
    rate = steps / cpu
    load = os.getloadavg()[0]
    text = (
        f"| {name} | {n} | {steps:.3g} | {1e6 * cpu / steps:.3g} us | {rate:.3g} | "
        f"{steps / wall:.3g} | {load:.1f} |"
    )
    print(text, flush=True)
    return text, rate


def bench_ringnav(seconds: float, repeat: int) -> tuple[list[str], dict[str, float], float]:
    """The table's ringnav rows, their rates by name and the first step's seconds."""
    rows, rates = [], {}
    env = gym.make("ringnav/RingEntry-v0")
    env.reset(seed=0)
    t0 = time.perf_counter()
    env.step(env.action_space.sample())  # compiles the kernel, or loads numba's cache
    first = time.perf_counter() - t0
    text, rates["single"] = row(
        'ringnav `gym.make("ringnav/RingEntry-v0")`',
        1,
        *timed(single_stepper(env), seconds, repeat),
    )
    rows.append(text)
    for n in SIZES:
        venv = gym.make_vec(
            "ringnav/RingEntry-v0", num_envs=n, vectorization_mode="vector_entry_point"
        )
        venv.reset(seed=0)
        step = vector_stepper(venv, np.random.default_rng(n))
        step()
        text, rates[f"vec{n}"] = row(
            'ringnav `make_vec(..., vectorization_mode="vector_entry_point")`',
            n,
            *timed(step, seconds, repeat),
        )
        rows.append(text)
    return rows, rates, first


def bench_cartpole(seconds: float, repeat: int) -> tuple[str, float]:
    env = CartPoleVectorEnv(num_envs=PROFILE_N)
    env.reset(seed=0)
    step = vector_stepper(env, np.random.default_rng(0))
    step()
    return row("Gymnasium `CartPoleVectorEnv`", PROFILE_N, *timed(step, seconds, repeat))


def bench_highway(seconds: float, repeat: int) -> tuple[str, float | None]:
    try:
        import highway_env  # noqa: F401
    except ImportError:
        line = (
            f"| highway-env `roundabout-v0` | 1 | skipped: highway-env is not installed "
            f"(`.venv/bin/python -m pip install {HIGHWAY}`) | | | | |"
        )
        print(line, flush=True)
        return line, None
    env = gym.make("roundabout-v0")
    env.reset(seed=0)
    step = single_stepper(env)
    step()
    text, rate = row(
        f"highway-env `roundabout-v0` ({md.version('highway-env')})",
        1,
        *timed(step, seconds, repeat),
    )
    return text, rate


def episodes(max_step: float) -> Episodes:
    """:data:`PROFILE_N` environments of the default config at ``sim.max_step``, reset
    from seeded random starts."""
    return episodes_of(PROFILE_N, max_step)


def episodes_of(n: int, max_step: float) -> Episodes:
    """``n`` environments of the default config at ``sim.max_step``, reset from seeded
    random starts."""
    ep = Episodes(EnvConfig(overrides={"sim.max_step": max_step}), n)
    rng = np.random.default_rng(0)
    for i in range(ep.n):
        ep.draw_start(i, rng)
    ep.reset(np.arange(ep.n, dtype=np.int64))
    return ep


def per_step_us(
    call: Callable[[], Any], steps: int, repeat: int, before: Callable[[], Any]
) -> float:
    """Least CPU microseconds per env-step of ``call`` (``steps`` env-steps a call)
    of ``repeat`` runs, each after ``before()``."""
    best = float("inf")
    for _ in range(repeat):
        before()
        c0 = time.process_time()
        call()
        best = min(best, time.process_time() - c0)
    return 1e6 * best / steps


#: Env steps (calls) timed per profile case: well inside an episode (1000 samples).
PROFILE_CALLS = 60
#: Control periods per member of the batch kernels' runs in the profile.
BATCH_STEPS = 60


class Case(NamedTuple):
    """One row of the profile, CPU us per env-step (per env for ``reset``), and the
    robots' positions after the timed steps."""

    max_step: float
    substeps: int
    env: float
    reset: float
    member: float
    block: float
    xy: Any


def profile(repeat: int) -> list[Case]:
    """The env step, one reset and the batch kernels at each of :data:`MAX_STEPS`, at
    :data:`PROFILE_N` envs with zero actions (the law alone)."""
    out = []
    for max_step in MAX_STEPS:
        ep = episodes(max_step)
        idx = np.arange(ep.n, dtype=np.int64)
        acts, on = np.zeros((ep.n, 2)), np.ones(ep.n, dtype=np.bool_)

        def steps(ep: Episodes = ep, acts: Any = acts, on: Any = on) -> None:
            for _ in range(PROFILE_CALLS):
                ep.step(acts, on)

        env_us = per_step_us(
            steps, ep.n * PROFILE_CALLS, repeat, lambda ep=ep, idx=idx: ep.reset(idx)
        )
        xy = np.array([ep.pose(i)[:2] for i in range(ep.n)])
        reset_us = per_step_us(lambda ep=ep, idx=idx: ep.reset(idx), ep.n, repeat, lambda: None)
        i, c = ep.inputs, ep.inputs.config
        M, F = np.full((ep.n, N_METRICS), np.nan), np.zeros((ep.n, N_FINAL))
        args = (i.params, ep.q0, ep.s0, i.table, i.table_start, i.table_len, i.valid,
                BATCH_STEPS, c.dt, c.substeps, c.divergence_radius, M, F)  # fmt: skip
        kernels = []
        for kernel in ("member", "block"):
            run = partial(kernel_numba.run_compiled, *args, threads=1, kernel=kernel)
            run()  # compile, or load the cache
            kernels.append(per_step_us(run, ep.n * BATCH_STEPS, repeat, lambda: None))
        out.append(Case(max_step, int(c.substeps), env_us, reset_us, *kernels, xy))
        print(out[-1][:-1], flush=True)
    return out


def wrapper(repeat: int) -> tuple[float, float]:
    """CPU us per env-step of :data:`PROFILE_N` envs (default config, zero actions):
    ``RingEntryVectorEnv.step`` and the ``Episodes.step`` under it, back to back."""
    env = RingEntryVectorEnv(num_envs=PROFILE_N)
    ep, on = env._ep, np.ones(PROFILE_N, dtype=np.bool_)
    acts = np.zeros((PROFILE_N, 2), dtype=np.float32)
    env.reset(seed=0)
    env.step(acts)

    def loop(call: Callable[[], Any]) -> None:
        for _ in range(PROFILE_CALLS):
            call()

    steps = PROFILE_N * PROFILE_CALLS
    again = partial(env.reset, seed=0)
    whole = per_step_us(partial(loop, partial(env.step, acts)), steps, repeat, again)
    inner = per_step_us(partial(loop, partial(ep.step, acts.astype(np.float64), on)), steps,
                        repeat, again)  # fmt: skip
    return whole, inner


def dispatch(repeat: int, calls: int = 2000) -> tuple[float, float]:
    """CPU us of one ``Episodes.step`` of one env: through numba's dispatcher (it types
    the arguments' named tuples on every call), and through the compiled overload's
    entry point (no typing)."""
    ep = episodes_of(1, DEFAULT_OVERRIDES["sim.max_step"])
    idx = np.zeros(1, dtype=np.int64)
    acts, on = np.zeros((1, 2)), np.ones(1, dtype=np.bool_)
    ep.step(acts, on)
    a = K.Actions(acts, ep.kind, ep.scale, ep.config.weights, on)
    (sig,) = ep._step.signatures
    entry = ep._step.overloads[sig].entry_point

    def loop(call: Callable[[], Any]) -> None:
        for _ in range(calls):
            call()

    via_dispatcher = per_step_us(partial(loop, partial(ep.step, acts, on)), calls, repeat,
                                 partial(ep.reset, idx))  # fmt: skip
    direct = per_step_us(partial(loop, partial(entry, ep.batch, a, ep.buffers)), calls, repeat,
                         partial(ep.reset, idx))  # fmt: skip
    return via_dispatcher, direct


def first_call(cold: bool) -> tuple[float, float, float, float] | None:
    """``(import, make and reset, first step, peak RSS GB)`` of a fresh process: with the
    numba cache as it is, or (``cold``) with an empty one; None if it failed."""
    env = {**os.environ, "NUMBA_NUM_THREADS": "1"}
    with tempfile.TemporaryDirectory() as tmp:
        if cold:
            env["NUMBA_CACHE_DIR"] = tmp
        cmd = [sys.executable, "-c", FIRST_CALL]
        timing = ["/usr/bin/time", "-f", "%M"] if Path("/usr/bin/time").exists() else []
        done = subprocess.run(timing + cmd, env=env, capture_output=True, text=True)
    if done.returncode != 0:
        print(done.stderr[-2000:], file=sys.stderr)
        return None
    imp, make, step = (float(v) for v in done.stdout.split()[-3:])
    rss = float(done.stderr.split()[-1]) / 1e6 if timing else float("nan")
    return imp, make, step, rss


NOTES = "## Notes (written by hand"


def kept_notes(path: Path) -> str:
    """The hand-written notes of the results file (from :data:`NOTES` on), kept by a rerun."""
    text = path.read_text(encoding="utf-8") if path.exists() else ""
    at = text.find(NOTES)
    return "\n" + text[at:] if at >= 0 else ""


def machine(load: tuple[float, float, float]) -> list[str]:
    v = versions()
    pk = ("numpy", "numba", "llvmlite", "gymnasium")
    vers = ", ".join(f"{p} {md.version(p)}" for p in pk)
    return [
        f"- machine: {cpu_model()}, nproc = {os.cpu_count()}; this process pinned to one core, "
        "numba on one thread (`NUMBA_NUM_THREADS=1`)",
        f"- ringnav {v['ringnav']} (git {v['git']}), Python {platform.python_version()}, {vers}",
        f"- load average at the end (1, 5, 15 min): {load[0]:.1f}, {load[1]:.1f}, {load[2]:.1f} "
        "(a shared machine; the 1-min load after each row is in its row)",
    ]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=1.0, help="CPU s per timing (default 1)")
    ap.add_argument("--repeat", type=int, default=3, help="timings per case, best kept")
    ap.add_argument("--cold", action="store_true", help="also time a cold compile (~5 min, 5 GB)")
    ap.add_argument("--out", type=Path, default=HERE / "RESULTS-envs.md")
    args = ap.parse_args()
    warnings.filterwarnings("ignore")  # highway-env's deprecation notice of roundabout-v0
    pin_to_one_core()
    t_start = time.perf_counter()
    cached = first_call(cold=False)
    cold = first_call(cold=True) if args.cold else None
    rows, rates, first = bench_ringnav(args.seconds, args.repeat)
    cart, cart_rate = bench_cartpole(args.seconds, args.repeat)
    hw, _ = bench_highway(args.seconds, args.repeat)
    prof = profile(args.repeat)
    via_dispatcher, direct = dispatch(args.repeat)
    whole, inner = wrapper(args.repeat)
    load = os.getloadavg()
    goal = 1e7
    top = rates[f"vec{PROFILE_N}"]
    command = "python benchmarks/bench_envs.py" + (" --cold" if args.cold else "")
    if args.seconds != 1.0 or args.repeat != 3:
        command += f" --seconds {args.seconds:g} --repeat {args.repeat}"
    d = DEFAULT_OVERRIDES
    lines = [
        "# Environments: env-steps/s per core",
        "",
        "Written by `benchmarks/bench_envs.py` (do not edit by hand above the notes).",
        "",
        f"- command: `{command}`",
        f"- ringnav's env: its default config (`fig2`, dt = {d['sim.dt']:g} s, sim.max_step = "
        f"{d['sim.max_step']:g} s, episodes of {d['sim.t_final']:g}"
        " s from random starts, residual actions); every contender steps fixed random "
        "actions; autoresets and resets are timed, the first step is not; best of "
        f"{args.repeat} timings of {args.seconds:g} CPU s each",
        *machine(load),
        "",
        "## Throughput, side by side",
        "",
        "| env | envs | env-steps timed | CPU per env-step | env-steps/s per core (CPU) | "
        "env-steps/s (wall) | load |",
        "|---|---:|---:|---:|---:|---:|---:|",
        *rows,
        cart,
        hw,
        "",
        f"Goal (issue 22): {goal:.0e} env-steps/s per core at {PROFILE_N} envs; measured "
        f"{top:.3g} ({top / goal:.2f} of it); CartPoleVectorEnv here: {cart_rate:.3g}.",
        "",
        "## First call",
        "",
        f"- first `step` in this process (numba's on-disk cache loaded): {first:.2f} s",
    ]
    if cached is not None:
        lines.append(
            f"- a fresh process, cache warm: import {cached[0]:.2f} s, `make_vec` and `reset` "
            f"{cached[1]:.2f} s, first `step` {cached[2]:.2f} s, peak RSS {cached[3]:.2f} GB"
        )
    if cold is not None:
        lines.append(
            f"- a fresh process, empty cache (cold compile): import {cold[0]:.2f} s, "
            f"`make_vec` and `reset` (compiles the reset) {cold[1]:.1f} s, first `step` "
            f"(compiles the step) {cold[2]:.1f} s, peak RSS {cold[3]:.2f} GB"
        )
    elif not args.cold:
        lines.append("- cold compile (empty numba cache): not timed in this run (`--cold`)")
    lines += [
        "",
        f"## Where the vector env's step goes ({PROFILE_N} envs, kernel calls only)",
        "",
        "CPU microseconds per env-step, zero actions (the law alone). *env step*: "
        "`Episodes.step` (the compiled "
        "`step_envs`: prepare, state row decoded, `stepper.step` (sample, metrics, the RK4 "
        "steps), reward, state row encoded, a second `sample` for the observation). *one "
        "reset*: `reset_envs` per env (prepare, init, one sample, observation, state row). "
        "*member* and *block*: the batch engine's compiled kernels on the same rows and "
        f"starts, {BATCH_STEPS} periods (one sample, metrics and the RK4 steps a period; "
        "no state row, no second sample; block runs members in SIMD lanes).",
        "",
        "| sim.max_step | RK4 steps a period | env step | one reset | member kernel | "
        f"block kernel | env step - member | position after {PROFILE_CALLS} steps, "
        f"distance to sim.max_step = {MAX_STEPS[-1]:g} s: largest (median) |",
        "|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    ref = prof[-1].xy  # the finest RK4 step; the same starts and steps in each case
    for c in prof:
        dev = np.hypot(*(c.xy - ref).T)
        lines.append(
            f"| {c.max_step:g} s | {c.substeps} | {c.env:.3f} | {c.reset:.3f} | {c.member:.3f} | "
            f"{c.block:.3f} | {c.env - c.member:.3f} | "
            f"{np.max(dev):.2g} m ({np.median(dev):.2g} m) |"
        )
    lo, hi = prof[0], prof[-1]
    ds = hi.substeps - lo.substeps

    def slope(f: str) -> float:
        return (getattr(hi, f) - getattr(lo, f)) / ds

    lines += [
        "",
        f"- one RK4 step: {slope('env'):.3f} us in the env step, {slope('member'):.3f} us in "
        f"the member kernel, {slope('block'):.3f} us in the block kernel (slopes from "
        f"{lo.substeps} to {hi.substeps} steps a period)",
        f"- the rest of an env step (at 0 RK4 steps): {lo.env - slope('env') * lo.substeps:.3f}"
        f" us; of the member kernel's: {lo.member - slope('member') * lo.substeps:.3f} us; of "
        f"the block kernel's: {lo.block - slope('block') * lo.substeps:.3f} us",
        f"- the wrapper at {PROFILE_N} envs (default config, zero actions): "
        f"`RingEntryVectorEnv.step` {whole:.3f} us an env-step, the `Episodes.step` under it "
        f"{inner:.3f} us",
        f"- one call at 1 env: `Episodes.step` through numba's dispatcher {via_dispatcher:.2f} us, "
        f"the compiled overload's entry point {direct:.2f} us; `RingEntryVectorEnv.step` "
        f"{1e6 / rates['vec1']:.2f} us, `gym.make`'s env (with its wrappers) "
        f"{1e6 / rates['single']:.2f} us",
        "",
        f"Whole run: {time.perf_counter() - t_start:.0f} s.",
        "",
    ]
    args.out.write_text("\n".join(lines) + kept_notes(args.out), encoding="utf-8")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
