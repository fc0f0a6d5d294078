"""Work-precision and chattering benchmarks of the Filippov engine and the discrete sign modes.

Run from the repository root (see ``benchmarks/README-filippov.md``)::

    .venv/bin/python benchmarks/bench_filippov.py            # about 5 minutes on 2 cores
    .venv/bin/python benchmarks/bench_filippov.py --quick    # a smoke run, under a minute

It prints markdown tables (redirect them into ``benchmarks/RESULTS-filippov.md``)
and saves ``benchmarks/work_precision_filippov.png`` and
``benchmarks/chattering_filippov.png``.

Work-precision: final-state error (norm of ``x, y, theta, x_r, y_r`` at
``t_final``) against wall time, all against one tight-tolerance Filippov run,
for the Filippov engine at several tolerances, the sampled engine (explicit
and implicit sign) at several ``h``, and plain ``scipy.integrate.solve_ivp``
(RK45, LSODA) on the discontinuous right-hand side with ``sign(e1)``, stopped
after a wall-time limit.

Chattering: for ``h`` in {1, 5, 10, 20} ms and each sign mode, over the last
5 s of the run: total variation of ``v`` and ``omega`` per second, RMS of
``dv/dt`` (finite difference over one period), and the largest ``|e1|``.
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy
from scipy.integrate import solve_ivp

from machine import cpu_model
from ringnav.dispatch import simulate
from ringnav.scenarios.build import build_loop, build_sim
from ringnav.scenarios.loader import load_scenario
from ringnav.sim.filippov import continuous_rhs, simulate_filippov
from ringnav.sim.trajectory import Trajectory

HERE = Path(__file__).resolve().parent
SCENARIOS = ("fig2", "fig3")


@dataclass(frozen=True)
class Point:
    """One run of the work-precision study."""

    scenario: str
    method: str
    setting: str
    seconds: float
    error: float  # NaN when the run did not finish
    note: str = ""


def final_state(traj: Trajectory) -> np.ndarray:
    return np.array([traj.x[-1], traj.y[-1], traj.theta[-1], traj.x_r[-1], traj.y_r[-1]])


def timed(fn: Callable[[], Trajectory]) -> tuple[Trajectory, float]:
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def run_filippov(name: str, t_final: float, rtol: float, atol: float) -> tuple[Trajectory, float]:
    sc = load_scenario(
        name,
        [f"sim.t_final={t_final}", "sim.method=filippov", f"sim.rtol={rtol}", f"sim.atol={atol}"],
    )
    loop, config = build_loop(sc), build_sim(sc)
    return timed(lambda: simulate_filippov(loop, config))


def run_sampled(
    name: str, t_final: float, h: float, sign: str, *extra: str
) -> tuple[Trajectory, float]:
    sc = load_scenario(
        name, [f"sim.t_final={t_final}", f"sim.dt={h}", f"controller.sign={sign}", *extra]
    )
    loop, config = build_loop(sc), build_sim(sc)
    return timed(lambda: simulate(loop, config))


class _OutOfTime(Exception):
    pass


def run_plain(
    name: str, t_final: float, method: str, rtol: float, limit: float
) -> tuple[np.ndarray | None, float, int, str]:
    """solve_ivp on the discontinuous field with sign(e1); stops after ``limit`` seconds."""
    sc = load_scenario(name, [f"sim.t_final={t_final}"])
    loop = build_loop(sc)
    rhs = continuous_rhs(loop, lambda e: np.sign(e[..., 0]))
    z0 = np.concatenate((loop.q0, loop.s0))
    calls = [0]
    reached = [0.0]
    deadline = time.perf_counter() + limit

    def f(t: float, z: np.ndarray) -> np.ndarray:
        calls[0] += 1
        reached[0] = max(reached[0], t)
        if calls[0] % 256 == 0 and time.perf_counter() > deadline:
            raise _OutOfTime
        return rhs(t, z)

    t0 = time.perf_counter()
    try:
        sol = solve_ivp(f, (0.0, t_final), z0, method=method, rtol=rtol, atol=rtol * 1e-3)
    except _OutOfTime:
        return None, time.perf_counter() - t0, calls[0], f"time limit at t = {reached[0]:.3g} s"
    seconds = time.perf_counter() - t0
    if not sol.success:
        return None, seconds, calls[0], sol.message
    return sol.y[:, -1], seconds, calls[0], ""


def work_precision(
    t_final: float, tols: list[float], steps: list[float], plain_tols: list[float], limit: float
) -> list[Point]:
    points: list[Point] = []
    for name in SCENARIOS:
        ref_traj, ref_s = run_filippov(name, t_final, 1e-12, 1e-14)
        ref = final_state(ref_traj)
        points.append(Point(name, "reference", "filippov rtol=1e-12", ref_s, 0.0))
        for tol in tols:
            traj, s = run_filippov(name, t_final, tol, tol * 1e-3)
            err = float(np.linalg.norm(final_state(traj) - ref))
            points.append(Point(name, "filippov", f"rtol={tol:g}", s, err))
        for sign in ("explicit", "implicit"):
            for h in steps:
                traj, s = run_sampled(name, t_final, h, sign)
                err = float(np.linalg.norm(final_state(traj) - ref))
                points.append(Point(name, f"sampled {sign}", f"h={h:g}", s, err))
        for method in ("RK45", "LSODA"):
            for tol in plain_tols:
                z, s, calls, note = run_plain(name, t_final, method, tol, limit)
                err = float("nan") if z is None else float(np.linalg.norm(z - ref))
                note = f"{calls} rhs calls" + (f"; {note}" if note else "")
                points.append(Point(name, f"solve_ivp {method}", f"rtol={tol:g}", s, err, note))
        print(f"work-precision {name} done", file=sys.stderr, flush=True)
    return points


@dataclass(frozen=True)
class Chatter:
    scenario: str
    mode: str
    h: float
    tv_v: float
    tv_omega: float
    rms_dv: float
    max_e1: float


def chattering_row(name: str, mode: str, h: float, traj: Trajectory, window: float) -> Chatter:
    tail = traj.t >= traj.t[-1] - window - 1e-12
    v, w, e1 = traj.v[tail], traj.omega[tail], traj.e1[tail]
    span = float(traj.t[tail][-1] - traj.t[tail][0])
    return Chatter(
        scenario=name,
        mode=mode,
        h=h,
        tv_v=float(np.sum(np.abs(np.diff(v)))) / span,
        tv_omega=float(np.sum(np.abs(np.diff(w)))) / span,
        rms_dv=float(np.sqrt(np.mean((np.diff(v) / h) ** 2))),
        max_e1=float(np.max(np.abs(e1))),
    )


def chattering(t_final: float, steps: list[float], window: float) -> tuple[list[Chatter], dict]:
    rows: list[Chatter] = []
    traces: dict[tuple[str, str], Trajectory] = {}
    for name in SCENARIOS:
        for h in steps:
            for mode in ("explicit", "implicit", "saturation"):
                traj, _ = run_sampled(name, t_final, h, mode)
                label = "saturation (phi = 0.01 m)" if mode == "saturation" else mode
                rows.append(chattering_row(name, label, h, traj, window))
                if abs(h - 0.01) < 1e-12:
                    traces[(name, mode)] = traj
            # A boundary layer wide enough to be stable at this h: h (k1 + ks/phi) < 2.
            ks = load_scenario(name)["controller.ks"]
            traj, _ = run_sampled(name, t_final, h, "saturation", f"controller.phi={h * ks}")
            rows.append(chattering_row(name, "saturation (phi = h ks)", h, traj, window))
            traj, _ = run_sampled(name, t_final, h, "implicit", "controller.observer_gain=1")
            rows.append(chattering_row(name, "implicit + drift observer", h, traj, window))
        sc = load_scenario(
            name,
            [f"sim.t_final={t_final}", "sim.method=filippov", "sim.dt=0.001"],
        )
        traj = simulate_filippov(build_loop(sc), build_sim(sc))
        rows.append(
            chattering_row(name, "filippov (continuous, sampled at 1 ms)", 1e-3, traj, window)
        )
        traces[(name, "filippov")] = traj
        print(f"chattering {name} done", file=sys.stderr, flush=True)
    return rows, traces


def fmt(x: float) -> str:
    return "n/a" if not np.isfinite(x) else f"{x:.3g}"


def print_tables(points: list[Point], rows: list[Chatter], t_final: float, limit: float) -> None:
    print(f"\n## Work-precision (t_final = {t_final:g} s, solve_ivp limit {limit:g} s)\n")
    print("| scenario | method | setting | wall time, s | final-state error | note |")
    print("|---|---|---|---:|---:|---|")
    for p in points:
        cells = (p.scenario, p.method, p.setting, f"{p.seconds:.3f}", fmt(p.error), p.note)
        print("| " + " | ".join(cells) + " |")
    print("\n## Chattering (last 5 s)\n")
    head = ("scenario", "mode", "h, ms", "TV(v), m/s per s", "TV(omega), rad/s per s")
    head += ("RMS dv/dt, m/s^2", "max abs e1, m")
    print("| " + " | ".join(head) + " |")
    print("|---|---|---:|---:|---:|---:|---:|")
    for r in rows:
        print(
            f"| {r.scenario} | {r.mode} | {r.h * 1e3:g} | {fmt(r.tv_v)} | {fmt(r.tv_omega)} "
            f"| {fmt(r.rms_dv)} | {fmt(r.max_e1)} |"
        )
    print("\n## Targets\n")
    for name in SCENARIOS:
        get = {(r.mode, r.h): r for r in rows if r.scenario == name}
        if ("explicit", 0.01) in get:
            ex, im = get[("explicit", 0.01)], get[("implicit", 0.01)]
            ratio = ex.tv_v / im.tv_v if im.tv_v > 0 else float("inf")
            print(
                f"- {name}, h = 10 ms: TV(v) explicit / implicit = {ratio:.3g} (target >= 100); "
                f"max abs e1 implicit {im.max_e1:.3g} m vs explicit {ex.max_e1:.3g} m"
            )
        fil = [p for p in points if p.scenario == name and p.method == "filippov"]
        rk = [p for p in points if p.scenario == name and p.method == "solve_ivp RK45"]
        fil9 = min((p.seconds for p in fil if p.error <= 1e-9), default=float("nan"))
        rk5 = min((p.seconds for p in rk if p.error <= 1e-5), default=float("nan"))
        print(
            f"- {name}: fastest filippov run with error <= 1e-9: {fmt(fil9)} s; "
            f"fastest RK45 run with error <= 1e-5: {fmt(rk5)} s"
            + (" (none within the time limit)" if not np.isfinite(rk5) else "")
        )


def plot(points: list[Point], traces: dict, out_dir: Path, limit: float) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(SCENARIOS), figsize=(11, 4.2), sharey=True)
    markers = {"filippov": "o-", "sampled explicit": "s-", "sampled implicit": "^-"}
    markers |= {"solve_ivp RK45": "x--", "solve_ivp LSODA": "d--"}
    for ax, name in zip(np.atleast_1d(axes), SCENARIOS, strict=True):
        for method, style in markers.items():
            pts = [p for p in points if p.scenario == name and p.method == method]
            ok = [p for p in pts if np.isfinite(p.error) and p.error > 0]
            if ok:
                ax.loglog([p.seconds for p in ok], [p.error for p in ok], style, label=method)
        ax.axvline(limit, color="grey", linestyle=":", label="solve_ivp time limit")
        ax.set_title(f"{name}: final-state error vs wall time")
        ax.set_xlabel("wall time, s")
        ax.grid(True, which="both", alpha=0.3)
    np.atleast_1d(axes)[0].set_ylabel("final-state error")
    np.atleast_1d(axes)[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out_dir / "work_precision_filippov.png", dpi=120)
    plt.close(fig)

    fig, axes = plt.subplots(2, len(SCENARIOS), figsize=(11, 6), sharex=True)
    for j, name in enumerate(SCENARIOS):
        for mode in ("explicit", "saturation", "implicit", "filippov"):
            traj = traces.get((name, mode))
            if traj is None:
                continue
            sel = (traj.t >= traj.t[-1] - 0.5) & (traj.t <= traj.t[-1])
            step = mode != "filippov"
            label = mode if mode == "filippov" else f"{mode}, h = 10 ms"
            if mode == "saturation":
                label = "saturation (phi = 0.01 m), h = 10 ms"
            style = {"linestyle": "--", "linewidth": 2.5} if mode == "filippov" else {}
            if mode == "implicit":
                style = {"linewidth": 4, "alpha": 0.6}
            if step:
                axes[0, j].step(traj.t[sel], traj.v[sel], where="post", label=label, **style)
            else:
                axes[0, j].plot(traj.t[sel], traj.v[sel], label=label, **style)
            axes[1, j].plot(traj.t[sel], traj.e1[sel], label=label, **style)
        axes[0, j].set_title(f"{name}: v over the last 0.5 s")
        axes[0, j].set_ylabel("v, m/s")
        axes[1, j].set_ylabel("e1, m")
        axes[1, j].set_xlabel("t, s")
    axes[0, 0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out_dir / "chattering_filippov.png", dpi=120)
    plt.close(fig)


def machine() -> str:
    cpu = cpu_model()
    import os

    return (
        f"- nproc: {os.cpu_count()}\n- CPU: {cpu}\n- Python {platform.python_version()}, "
        f"numpy {np.__version__}, scipy {scipy.__version__}"
    )


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="short smoke run")
    p.add_argument("--limit", type=float, default=15.0, help="solve_ivp wall-time limit, s")
    p.add_argument("--out", type=Path, default=HERE, help="folder for the PNG figures")
    args = p.parse_args()
    if args.quick:
        t_final, tols, steps, plain = 2.0, [1e-4, 1e-8], [1e-2, 1e-3], [1e-3]
        chat_t, chat_steps, limit = 6.0, [0.01], min(args.limit, 3.0)
    else:
        t_final, tols, steps = 10.0, [1e-4, 1e-6, 1e-8, 1e-10], [1e-2, 4e-3, 1e-3, 4e-4]
        plain, chat_t, chat_steps, limit = (
            [1e-3, 1e-4, 1e-5],
            10.0,
            [1e-3, 5e-3, 1e-2, 2e-2],
            args.limit,
        )
    print("# Benchmark run\n")
    print(machine())
    print(flush=True)
    points = work_precision(t_final, tols, steps, plain, limit)
    rows, traces = chattering(chat_t, chat_steps, 5.0)
    print_tables(points, rows, t_final, limit)
    args.out.mkdir(parents=True, exist_ok=True)
    plot(points, traces, args.out, limit)
    print("\nfigures: work_precision_filippov.png, chattering_filippov.png")


if __name__ == "__main__":
    main()
