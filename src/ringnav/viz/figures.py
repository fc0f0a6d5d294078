"""Figures in the paper's layout, from a :class:`~ringnav.results.RunResult`."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ringnav.io.outdir import save_figure
from ringnav.references.ring import Ring

if TYPE_CHECKING:  # pragma: no cover
    from ringnav.results import RunResult
    from ringnav.sim.trajectory import Trajectory

#: Plotted points per curve; longer signals are reduced to their min/max envelope.
MAX_POINTS = 3000


def envelope(
    t: np.ndarray, y: np.ndarray, max_points: int = MAX_POINTS
) -> tuple[np.ndarray, np.ndarray]:
    """Reduce ``(t, y)`` to at most ``max_points`` keeping each bucket's min and max.

    A chattering input then still shows its full band, and figures of hour-long
    runs render in a fraction of a second.
    """
    n = y.size
    if n <= max_points:
        return t, y
    size = int(np.ceil(2 * n / max_points))
    m = n // size
    yb = y[: m * size].reshape(m, size)
    tb = t[: m * size].reshape(m, size)
    lo, hi = np.nanargmin(yb, axis=1), np.nanargmax(yb, axis=1)
    first = np.minimum(lo, hi)
    second = np.maximum(lo, hi)
    rows = np.arange(m)
    tt = np.column_stack((tb[rows, first], tb[rows, second])).ravel()
    yy = np.column_stack((yb[rows, first], yb[rows, second])).ravel()
    return np.append(tt, t[m * size :]), np.append(yy, y[m * size :])


def _plot(ax: Axes, t: np.ndarray, y: np.ndarray, **kw: object) -> None:
    ax.plot(*envelope(t, y), **kw)  # type: ignore[arg-type]


def draw_ring(ax: Axes, ring: Ring, **kw: object) -> None:
    """The target circle, dashed."""
    cx, cy, rho = ring.cx, ring.cy, ring.rho
    a = np.linspace(0, 2 * np.pi, 361)
    style: dict[str, object] = {"color": "tab:blue", "ls": "--", "lw": 1.2, "label": "ring"}
    style.update(kw)
    ax.plot(cx + rho * np.cos(a), cy + rho * np.sin(a), **style)  # type: ignore[arg-type]


def panel_trajectory(ax: Axes, traj: Trajectory, ring: Ring) -> None:
    """(a) The plane: robot, reference and ring."""
    draw_ring(ax, ring)
    ax.plot(traj.x_r, traj.y_r, color="tab:red", lw=1.0, label="reference")
    ax.plot(traj.x, traj.y, color="k", lw=1.4, label="robot")
    ax.plot(traj.x[0], traj.y[0], "ko", ms=4)
    ax.plot(traj.x_r[0], traj.y_r[0], "o", color="tab:red", ms=4)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("(a) trajectory")


def panel_errors(ax: Axes, traj: Trajectory, ring: Ring) -> None:
    """(b) The body-frame errors (22)."""
    del ring
    for name, label in (("e1", "$e_1$ [m]"), ("e2", "$e_2$ [m]"), ("e3", "$e_3$ [rad]")):
        _plot(ax, traj.t, traj.signals[name], lw=1.0, label=label)
    ax.set_xlabel("t [s]")
    ax.set_title("(b) tracking errors")


def panel_inputs(ax: Axes, traj: Trajectory, ring: Ring) -> None:
    """(c) The inputs v and omega."""
    del ring
    _plot(ax, traj.t, traj.v, lw=1.0, label="v [m/s]")
    _plot(ax, traj.t, traj.omega, lw=1.0, label=r"$\omega$ [rad/s]")
    ax.set_xlabel("t [s]")
    ax.set_title("(c) control inputs")


def _robot_vs_reference(
    ax: Axes, traj: Trajectory, names: tuple[str, str], labels: tuple[str, str], unit: str
) -> None:
    _plot(ax, traj.t, traj.signals[names[0]], lw=1.2, label=labels[0])
    _plot(ax, traj.t, traj.signals[names[1]], lw=1.0, ls="--", label=labels[1])
    ax.set_xlabel("t [s]")
    ax.set_ylabel(unit)


def panel_orientation(ax: Axes, traj: Trajectory, ring: Ring) -> None:
    """(d) Robot and reference headings (continuous)."""
    del ring
    _robot_vs_reference(ax, traj, ("theta", "theta_r"), (r"$\theta$", r"$\theta_r$"), "[rad]")
    ax.set_title("(d) orientation")


def panel_angular_velocity(ax: Axes, traj: Trajectory, ring: Ring) -> None:
    """(e) Robot and reference turn rates."""
    del ring
    labels = (r"$\omega$", r"$\omega_r$")
    _robot_vs_reference(ax, traj, ("omega", "omega_r"), labels, "[rad/s]")
    ax.set_title("(e) angular velocities")


def panel_lyapunov(ax: Axes, traj: Trajectory, ring: Ring) -> None:
    """(f) The Lyapunov function (31) along the run (log scale)."""
    del ring
    _plot(ax, traj.t, np.maximum(traj.V, 1e-16), lw=1.2, color="tab:purple")
    ax.set_yscale("log")
    ax.set_xlabel("t [s]")
    ax.set_title("(f) Lyapunov function V (31)")


PANELS: dict[str, Callable[[Axes, Trajectory, Ring], None]] = {
    "trajectory": panel_trajectory,
    "errors": panel_errors,
    "inputs": panel_inputs,
    "orientation": panel_orientation,
    "angular_velocity": panel_angular_velocity,
    "lyapunov": panel_lyapunov,
}


def _finish(ax: Axes) -> None:
    ax.grid(True, alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8, loc="best")


def run_figure(traj: Trajectory, ring: Ring, title: str = "") -> Figure:
    """All panels of a closed-loop run on one figure, in the paper's order."""
    fig = Figure(figsize=(15, 8.5), layout="constrained")
    axes = fig.subplots(2, 3)
    for ax, draw in zip(axes.ravel(), PANELS.values(), strict=True):
        draw(ax, traj, ring)
        _finish(ax)
    if title:
        fig.suptitle(title)
    return fig


def portrait_figure(result: RunResult) -> Figure:
    """Fig. 1: the oscillator's vector field, its cycle and the trajectory."""
    from ringnav.scenarios.build import build_reference

    traj = result.trajectory
    ring = result.ring
    cx, cy, rho = ring.cx, ring.cy, ring.rho
    ref = build_reference(result.scenario)
    span = 1.8 * max(rho, float(np.max(np.hypot(traj.x_r - cx, traj.y_r - cy))))
    g = np.linspace(-span, span, 25)
    gx, gy = np.meshgrid(cx + g, cy + g)
    f = ref.rhs(0.0, np.stack((gx, gy), axis=-1))
    norm = np.hypot(f[..., 0], f[..., 1])
    norm[norm == 0] = 1.0
    fig = Figure(figsize=(6.5, 6.5), layout="constrained")
    ax = fig.subplots()
    ax.quiver(gx, gy, f[..., 0] / norm, f[..., 1] / norm, color="0.55", width=0.002, scale=40)
    draw_ring(ax, ring, label=f"limit cycle r = {rho:g}")
    ax.plot(traj.x_r, traj.y_r, color="tab:red", lw=1.6, label="VdP trajectory")
    ax.plot(traj.x_r[0], traj.y_r[0], "o", color="tab:red")
    ax.set_aspect("equal")
    ax.set_xlim(cx - span, cx + span)
    ax.set_ylim(cy - span, cy + span)
    ax.set_xlabel("$x_r$ [m]")
    ax.set_ylabel("$y_r$ [m]")
    ax.set_title("Phase portrait of the modified Van der Pol oscillator (14)-(15)")
    _finish(ax)
    return fig


def save_run_figures(result: RunResult, out: Path) -> list[Path]:
    """Write the run's PNGs into ``out``: the composite and one file per panel."""
    paths: list[Path] = []
    label = result.scenario.config.scenario.figure or result.scenario.name
    if result.scenario.config.scenario.kind == "portrait":
        fig = portrait_figure(result)
        paths.append(out / "portrait.png")
        save_figure(fig, paths[-1], dpi=120)
        return paths
    traj = result.trajectory
    fig = run_figure(traj, result.ring, title=f"{label}: {result.scenario.name}")
    paths.append(out / "figure.png")
    save_figure(fig, paths[-1], dpi=110)
    for name, draw in PANELS.items():
        # fixed margins: a layout engine would cost more than the drawing
        fig = Figure(figsize=(6, 4.5))
        ax = fig.subplots()
        fig.subplots_adjust(left=0.14, right=0.97, bottom=0.12, top=0.92)
        draw(ax, traj, result.ring)
        _finish(ax)
        paths.append(out / f"{name}.png")
        save_figure(fig, paths[-1], dpi=110)
    return paths
