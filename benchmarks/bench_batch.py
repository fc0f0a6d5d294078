"""Closed-loop robot-steps per second: batch engine (compiled, numpy), single-run engine,
a plain Python loop and ``scipy.integrate.solve_ivp``; plus the memory of a 10^6-run sweep.

One robot-step is one control sample (errors (22), law (26)-(27)) plus the
plant/reference update to the next sample (one RK4 step at dt = max_step = 1 ms).
Every contender simulates the Fig. 2 closed loop (VdP reference, explicit sign,
no disturbance) from random starts around the ring; each reports
``members * samples / wall time``. Run from the repository root::

    .venv/bin/python benchmarks/bench_batch.py            # writes benchmarks/RESULTS-batch.md
    .venv/bin/python benchmarks/bench_batch.py --quick    # a smaller, faster run
"""

from __future__ import annotations

import argparse
import importlib.metadata as md
import os
import platform
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

from machine import cpu_model
from ringnav.batch import simulate_batch
from ringnav.batch.layout import N_FINAL, N_METRICS
from ringnav.batch.scalar import run_members_python
from ringnav.dispatch import simulate
from ringnav.drivers.runner import run
from ringnav.scenarios import build_controller, build_loop, build_reference, load_scenario
from ringnav.scenarios.pack import pack
from ringnav.sim import ClosedLoop, SimConfig

HERE = Path(__file__).resolve().parent


def starts(n: int, seed: int = 0) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    x, y = rng.uniform(-4, 4, n), rng.uniform(-4, 4, n)
    return {
        "robot.x0": x,
        "robot.y0": y,
        "robot.theta0": rng.uniform(-np.pi, np.pi, n),
        "reference.x0": x + 0.1,
        "reference.y0": y,
    }


#: Wall and CPU seconds (all threads of this process) of the best repetition of the last
#: ``timed`` call.
LAST_CPU = [0.0]
LAST_WALL = [1.0]


def timed(fn: Callable[[], object], repeat: int = 1) -> float:
    """Best wall time of ``repeat`` calls; its CPU time goes to ``LAST_CPU``."""
    best = np.inf
    for _ in range(repeat):
        c0 = time.process_time()
        t0 = time.perf_counter()
        fn()
        el = time.perf_counter() - t0
        if el < best:
            best = el
            LAST_CPU[0] = time.process_time() - c0
            LAST_WALL[0] = el
    return float(best)


def bench_batch(backend: str, n: int, t_final: float, threads: int | None) -> float:
    sc = load_scenario("fig2", [f"sim.t_final={t_final}"])
    inputs = pack(sc, starts(n))
    steps = n * inputs.config.n_steps
    if backend == "numba":  # compile (or load the cache) outside the timing
        simulate_batch(pack(sc, {k: v[:2] for k, v in starts(2).items()}), backend="numba")
    el = timed(lambda: simulate_batch(inputs, backend=backend, threads=threads), repeat=2)  # type: ignore[arg-type]
    return steps / el


def bench_member_kernel(n: int, t_final: float, threads: int) -> float:
    """The straightforward compiled loop: each member's own time loop (kernel='member')."""
    from ringnav.batch import kernel_numba

    sc = load_scenario("fig2", [f"sim.t_final={t_final}"])
    i = pack(sc, starts(n))
    c = i.config
    M, F = np.full((n, N_METRICS), np.nan), np.zeros((n, N_FINAL))
    args = (i.params, i.q0, i.s0, i.table, i.table_start, i.table_len, i.valid)
    rest = (c.n_steps, c.dt, c.substeps, c.divergence_radius, M, F)
    kernel_numba.run_compiled(*args, *rest, threads=threads, kernel="member")
    el = timed(
        lambda: kernel_numba.run_compiled(*args, *rest, threads=threads, kernel="member"),
        repeat=2,
    )
    return n * c.n_steps / el


def bench_python_loop(n: int, t_final: float) -> float:
    sc = load_scenario("fig2", [f"sim.t_final={t_final}"])
    i = pack(sc, starts(n))
    c = i.config
    M, F = np.full((n, N_METRICS), np.nan), np.zeros((n, N_FINAL))
    args = (i.params, i.q0, i.s0, i.table, i.table_start, i.table_len, i.valid)
    el = timed(
        lambda: run_members_python(*args, c.n_steps, c.dt, c.substeps, c.divergence_radius, M, F)
    )
    return n * c.n_steps / el


def bench_single_run(n: int, t_final: float) -> float:
    scs = [
        load_scenario(
            "fig2",
            [f"sim.t_final={t_final}", *(f"{k}={float(v[j])!r}" for k, v in starts(n).items())],
        )
        for j in range(n)
    ]
    run(scs[0])  # compile (or load the kernel cache) outside the timing
    el = timed(lambda: [run(sc) for sc in scs])
    return n * round(t_final / 1e-3) / el


def bench_single(how: str, n: int, t_final: float) -> float:
    """One run at a time through ``simulate``: on the kernel (compiled or interpreted)
    or on the numpy engine (what runs the loops the kernel does not model)."""
    from ringnav.batch.single import simulate_single

    s = starts(n)
    loops = [
        build_loop(
            load_scenario(
                "fig2", [f"sim.t_final={t_final}", *(f"{k}={float(v[j])!r}" for k, v in s.items())]
            )
        )
        for j in range(n)
    ]
    cfg = SimConfig(t_final=t_final)
    if how == "compiled":
        simulate_single(loops[0], SimConfig(t_final=0.01), compiled=True)  # compile/load first
        el = timed(lambda: [simulate_single(lp, cfg, compiled=True) for lp in loops], repeat=3)
    elif how == "interpreted":
        el = timed(lambda: [simulate_single(lp, cfg, compiled=False) for lp in loops])
    else:
        el = timed(lambda: [simulate(lp, cfg, engine="numpy") for lp in loops])
    return n * cfg.n_steps / el


def bench_core_batched(n: int, t_final: float) -> float:
    """The core engine's own batching: shared reference/controller, batched q0, s0."""
    sc = load_scenario("fig2", [f"sim.t_final={t_final}"])
    s = starts(n)
    loop = ClosedLoop(
        reference=build_reference(sc),
        controller=build_controller(sc),
        q0=np.stack((s["robot.x0"], s["robot.y0"], s["robot.theta0"]), axis=-1),
        s0=np.stack((s["reference.x0"], s["reference.y0"]), axis=-1),
    )
    cfg = SimConfig(t_final=t_final)
    el = timed(lambda: simulate(loop, cfg))
    return n * cfg.n_steps / el


def bench_solve_ivp(n: int, t_final: float) -> float:
    """What a user would write: the continuous closed loop, RK45, max_step = control period."""
    sc = load_scenario("fig2")
    ref, ctrl = build_reference(sc), build_controller(sc)
    g = ctrl.gains
    s = starts(n)

    def rhs(t: float, z: np.ndarray) -> np.ndarray:
        x, y, th, xr, yr = z
        sig = ref.signals(t, np.array([xr, yr]))
        dx, dy = float(sig.x_r) - x, float(sig.y_r) - y
        c, sn = np.cos(th), np.sin(th)
        e1, e2 = c * dx + sn * dy, -sn * dx + c * dy
        e3 = (float(sig.theta_r) - th + np.pi) % (2 * np.pi) - np.pi
        om = float(sig.omega_r) + g.k2 * float(sig.v_r) * e2 + g.k3 * np.sin(e3)
        v = g.k1 * e1 + g.ks * np.sign(e1) + float(sig.v_r) * np.cos(e3)
        fr = ref.rhs(t, np.array([xr, yr]))
        return np.array([v * c, v * sn, om, fr[0], fr[1]])

    def all_runs() -> None:
        for j in range(n):
            z0 = [s["robot.x0"][j], s["robot.y0"][j], s["robot.theta0"][j]]
            z0 += [s["reference.x0"][j], s["reference.y0"][j]]
            solve_ivp(rhs, (0.0, t_final), z0, method="RK45", max_step=1e-3)

    el = timed(all_runs)
    return n * round(t_final / 1e-3) / el


SWEEP = """
[sweep]
base = "fig2"
set = ["sim.t_final={t_final}"]
seed = 1
chunk_size = {chunk}

[sweep.link]
"reference.x0" = "robot.x0"
"reference.y0" = "robot.y0"

[grid]
"robot.x0" = {{start = -6, stop = 6, num = {side}}}
"robot.y0" = {{start = -6.01, stop = 6.01, num = {side}}}
"""


SWEEP_RANDOM = """
[sweep]
base = "fig2"
set = ["sim.t_final={t_final}"]
seed = 1
chunk_size = {chunk}

[sweep.link]
"reference.x0" = "robot.x0"

[random]
n = {n}
"robot.x0" = {{dist = "uniform", low = -6, high = 6}}
"""


# The child reports its own peak RSS (VmHWM of its address space, which starts
# fresh at exec; getrusage's ru_maxrss would include the parent's RSS at fork).
_CHILD = (
    "import sys\n"
    "from ringnav.cli import main\n"
    "code = main(sys.argv[1:])\n"
    "hwm = [l for l in open('/proc/self/status') if l.startswith('VmHWM')][0]\n"
    "print(hwm.split()[1])\n"
    "sys.exit(code)\n"
)


def sweep_memory(text: str) -> tuple[float, float]:
    """Run a real ``ringnav sweep`` in a fresh child process; (its peak RSS in MiB, seconds)."""
    with tempfile.TemporaryDirectory() as tmp:
        spec = Path(tmp) / "spec.toml"
        spec.write_text(text)
        t0 = time.perf_counter()
        done = subprocess.run(
            [sys.executable, "-c", _CHILD, "sweep", str(spec), "--out", str(Path(tmp) / "o"),
             "--quiet"],
            check=True, capture_output=True, text=True,
        )  # fmt: skip
        el = time.perf_counter() - t0
    return int(done.stdout.split()[-1]) / 1024.0, el


def machine() -> list[str]:
    model = cpu_model()
    pk = ("numpy", "scipy", "numba", "llvmlite", "pyarrow", "dask")
    vers = ", ".join(f"{p} {md.version(p)}" for p in pk if _has(p))
    return [
        f"- CPU: {model}, nproc = {os.cpu_count()}",
        f"- Python {platform.python_version()} on {platform.system()} {platform.machine()}",
        f"- {vers}",
    ]


def _has(p: str) -> bool:
    try:
        md.version(p)
    except md.PackageNotFoundError:
        return False
    return True


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="smaller problem sizes")
    ap.add_argument("--out", default=str(HERE / "RESULTS-batch.md"))
    ap.add_argument("--sweep-side", type=int, default=1000, help="sweep of side^2 runs")
    args = ap.parse_args()
    q = args.quick
    load0 = os.getloadavg()
    rows: list[tuple[str, str, float, float]] = []

    def add(name: str, work: str, rate: float) -> None:
        # Per CPU-second rate: the same work divided by the CPU time it used.
        cpu_rate = rate * LAST_WALL[0] / max(LAST_CPU[0], 1e-12)
        rows.append((name, work, rate, cpu_rate))
        print(f"{name:52s} {work:20s} {rate:11.4g} /s wall {cpu_rate:11.4g} /CPU-s", flush=True)

    n, t = (500, 2.0) if q else (4000, 10.0)
    add("batch, compiled (numba), 2 threads", f"{n} runs x {t:g} s", bench_batch("numba", n, t, 2))
    add("batch, compiled (numba), 1 thread", f"{n} runs x {t:g} s", bench_batch("numba", n, t, 1))
    add(
        "compiled member loop (kernel='member'), 2 threads",
        f"{n} runs x {t:g} s",
        bench_member_kernel(n, t, 2),
    )
    add(
        "compiled member loop (kernel='member'), 1 thread",
        f"{n} runs x {t:g} s",
        bench_member_kernel(n, t, 1),
    )
    nn, tn = (500, 0.5) if q else (4000, 1.0)
    add("batch, numpy", f"{nn} runs x {tn:g} s", bench_batch("numpy", nn, tn, None))
    add(
        "core engine, batched q0/s0 (ringnav.sim)",
        f"{nn} runs x {tn:g} s",
        bench_core_batched(nn, tn),
    )
    ns, ts = (5, 5.0) if q else (20, 20.0)
    add(
        "single run, compiled kernel (simulate; default with numba)",
        f"{ns} runs x {ts:g} s",
        bench_single("compiled", ns, ts),
    )
    add(
        "single-run command path (ringnav.drivers.runner.run, with metrics)",
        f"{ns} runs x {ts:g} s",
        bench_single_run(ns, ts),
    )
    add(
        "single run, interpreted kernel (simulate; default without numba)",
        "4 runs x 1 s",
        bench_single("interpreted", 4, 1.0),
    )
    add("plain Python loop (scalar member code)", "4 runs x 1 s", bench_python_loop(4, 1.0))
    add(
        "single run, numpy engine (simulate engine='numpy')",
        "4 runs x 1 s",
        bench_single("numpy", 4, 1.0),
    )
    add("solve_ivp RK45, max_step = dt, per run", "2 runs x 1 s", bench_solve_ivp(2, 1.0))
    side = 100 if q else args.sweep_side
    runs = side * side
    rss_r, el_r = sweep_memory(SWEEP_RANDOM.format(t_final=0.05, chunk=10_000, n=runs))
    print(f"random sweep of {runs} runs (t_final 0.05 s): peak RSS {rss_r:.0f} MiB in {el_r:.0f} s")
    rss, el = sweep_memory(SWEEP.format(t_final=0.05, chunk=10_000, side=side))
    print(f"grid sweep of {runs} runs (t_final 0.05 s): peak RSS {rss:.0f} MiB in {el:.0f} s")

    load1 = os.getloadavg()
    ivp = rows[-1][2]
    lines = [
        "# Batch engine benchmark",
        "",
        "Written by `benchmarks/bench_batch.py`"
        + (" --quick" if q else "")
        + "; all rows measured side by side in one run.",
        "One robot-step = one control sample (errors (22), law (26)-(27), explicit sign)",
        "plus the RK4 update of robot and VdP reference to the next sample",
        "(dt = max_step = 1 ms). Work: the Fig. 2 closed loop from random starts.",
        "",
        "`robot-steps/s` is wall-clock; `per CPU-second` divides the same work by the",
        "CPU time the process used (all its threads): on an idle machine a kernel that",
        "scales perfectly on 2 cores reaches 2x its per-CPU-second rate.",
        "",
        "| contender | work | robot-steps/s | per CPU-second | vs solve_ivp |",
        "|---|---|---:|---:|---:|",
    ]
    lines += [f"| {a} | {w} | {r:.3g} | {c:.3g} | {r / ivp:.3g}x |" for a, w, r, c in rows]
    lines += [
        "",
        f"Memory of real `ringnav sweep` runs of {runs} runs each (t_final = 0.05 s,",
        "chunks of 10 000; results stream to Parquet chunk by chunk, no time series",
        "is stored):",
        "",
        f"- random draws of robot.x0 (Parquet only): peak RSS {rss_r:.0f} MiB, {el_r:.0f} s;",
        f"- pure grid over robot.x0 x robot.y0 (Parquet + netCDF): peak RSS {rss:.0f} MiB,",
        f"  {el:.0f} s. The netCDF step holds the whole grid of metrics in memory",
        "  (xarray), so its peak grows with the grid; the Parquet path does not.",
        "",
        "Machine:",
        "",
        *machine(),
        f"- load average (1 min) before / after: {load0[0]:.2f} / {load1[0]:.2f}"
        " (the machine is shared; wall-clock rates drop when other jobs run)",
        "",
    ]
    Path(args.out).write_text("\n".join(lines))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
