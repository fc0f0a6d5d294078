"""Figures in the paper's layout, from a :class:`~ringnav.io.results.RunResult`.

The panels are those of the paper's Figs. 2-4: (a) the plane, (b) the tracking
errors, (c) the inputs, (d) the headings, (e) the turn rates, plus (f) the
Lyapunov function (31) and, for a disturbed run, (g) the disturbances. Every
axis holds one quantity and names it with its SI unit; a panel with two units
((b): e1, e2 in m and e3 in rad; (c): v in m/s and omega in rad/s; (g)) is two
axes stacked on a shared time axis. A chattering input is drawn as its moving
mean and min-max envelope (:mod:`ringnav.viz.signals`).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.gridspec import SubplotSpec

from ringnav.io.outdir import save_figure
from ringnav.references.ring import Ring
from ringnav.viz.layout import BACKGROUND, settle_legends
from ringnav.viz.signals import chatters, envelope, moving_band

if TYPE_CHECKING:  # pragma: no cover
    from ringnav.io.results import RunResult
    from ringnav.sim.trajectory import Trajectory

#: Draws one panel into ``spec`` of a figure and returns its axes.
Panel = Callable[[Figure, SubplotSpec, "Trajectory", Ring], list[Axes]]

T_LABEL = "t [s]"


def _plot(ax: Axes, t: np.ndarray, y: np.ndarray, **kw: object) -> None:
    ax.plot(*envelope(t, y), **kw)  # type: ignore[arg-type]


def plot_input(ax: Axes, t: np.ndarray, y: np.ndarray, label: str, color: str) -> None:
    """An input (or disturbance): the plain line, or its moving mean and envelope when
    it chatters.

    The window (:data:`~ringnav.viz.signals.CHATTER_WINDOW`) is named in the legend.
    """
    if not chatters(y):
        _plot(ax, t, y, lw=1.2, color=color, label=label)
        return
    band = moving_band(t, y)
    w = f"{band.window:.3g} s"
    ax.fill_between(
        band.t, band.lo, band.hi, color=color, alpha=0.25, lw=0, label=f"{label}: min-max over {w}"
    )
    ax.plot(band.t, band.mean, color=color, lw=1.3, label=f"{label}: mean over {w}")


def draw_ring(ax: Axes, ring: Ring, **kw: object) -> None:
    """The target circle, dashed."""
    cx, cy, rho = ring.cx, ring.cy, ring.rho
    a = np.linspace(0, 2 * np.pi, 361)
    style: dict[str, object] = {"color": "tab:blue", "ls": "--", "lw": 1.2, "label": "ring"}
    style.update(kw)
    ax.plot(cx + rho * np.cos(a), cy + rho * np.sin(a), **style)  # type: ignore[arg-type]


def _stacked(fig: Figure, spec: SubplotSpec) -> tuple[Axes, Axes]:
    inner = spec.subgridspec(2, 1, hspace=0.0)
    top = fig.add_subplot(inner[0])
    bottom = fig.add_subplot(inner[1], sharex=top)
    top.tick_params(labelbottom=False)
    bottom.set_xlabel(T_LABEL)
    return top, bottom


def panel_trajectory(fig: Figure, spec: SubplotSpec, traj: Trajectory, ring: Ring) -> list[Axes]:
    """(a) The plane: robot, reference and ring; dots mark the starts."""
    ax = fig.add_subplot(spec)
    draw_ring(ax, ring)
    ax.plot(traj.x_r, traj.y_r, color="tab:red", lw=1.0, label="reference")
    ax.plot(traj.x, traj.y, color="k", lw=1.4, label="robot")
    ax.plot(traj.x[0], traj.y[0], "ko", ms=4)
    ax.plot(traj.x_r[0], traj.y_r[0], "o", color="tab:red", ms=4)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("(a) trajectory")
    return [ax]


def panel_errors(fig: Figure, spec: SubplotSpec, traj: Trajectory, ring: Ring) -> list[Axes]:
    """(b) The body-frame errors (22): e1, e2 in m above e3 in rad."""
    del ring
    top, bottom = _stacked(fig, spec)
    _plot(top, traj.t, traj.e1, lw=1.0, color="tab:blue", label="$e_1$")
    _plot(top, traj.t, traj.e2, lw=1.0, color="tab:orange", label="$e_2$")
    _plot(bottom, traj.t, traj.e3, lw=1.0, color="tab:green", label="$e_3$")
    top.set_ylabel("$e_1$, $e_2$ [m]")
    bottom.set_ylabel("$e_3$ [rad]")
    top.set_title("(b) tracking errors")
    return [top, bottom]


def panel_inputs(fig: Figure, spec: SubplotSpec, traj: Trajectory, ring: Ring) -> list[Axes]:
    """(c) The inputs: v in m/s above omega in rad/s."""
    del ring
    top, bottom = _stacked(fig, spec)
    plot_input(top, traj.t, traj.v, "$v$", "tab:blue")
    plot_input(bottom, traj.t, traj.omega, r"$\omega$", "tab:orange")
    top.set_ylabel("$v$ [m/s]")
    bottom.set_ylabel(r"$\omega$ [rad/s]")
    top.set_title("(c) control inputs")
    return [top, bottom]


def panel_orientation(fig: Figure, spec: SubplotSpec, traj: Trajectory, ring: Ring) -> list[Axes]:
    """(d) Robot and reference headings (continuous)."""
    del ring
    ax = fig.add_subplot(spec)
    _plot(ax, traj.t, traj.theta, lw=1.2, label=r"$\theta$")
    _plot(ax, traj.t, traj.theta_r, lw=1.0, ls="--", label=r"$\theta_r$")
    ax.set_xlabel(T_LABEL)
    ax.set_ylabel(r"$\theta$, $\theta_r$ [rad]")
    ax.set_title("(d) orientation")
    return [ax]


def panel_angular_velocity(
    fig: Figure, spec: SubplotSpec, traj: Trajectory, ring: Ring
) -> list[Axes]:
    """(e) Robot and reference turn rates."""
    del ring
    ax = fig.add_subplot(spec)
    plot_input(ax, traj.t, traj.omega, r"$\omega$", "tab:blue")
    _plot(ax, traj.t, traj.omega_r, lw=1.0, ls="--", color="tab:orange", label=r"$\omega_r$")
    ax.set_xlabel(T_LABEL)
    ax.set_ylabel(r"$\omega$, $\omega_r$ [rad/s]")
    ax.set_title("(e) angular velocities")
    return [ax]


def panel_lyapunov(fig: Figure, spec: SubplotSpec, traj: Trajectory, ring: Ring) -> list[Axes]:
    """(f) The Lyapunov function (31) along the run (log scale); with k2 in 1/m^2 it is in m^2."""
    del ring
    ax = fig.add_subplot(spec)
    _plot(ax, traj.t, np.maximum(traj.V, 1e-16), lw=1.2, color="tab:purple")
    ax.set_yscale("log")
    ax.set_xlabel(T_LABEL)
    ax.set_ylabel("V [m$^2$]")
    ax.set_title("(f) Lyapunov function V (31)")
    return [ax]


def panel_disturbances(fig: Figure, spec: SubplotSpec, traj: Trajectory, ring: Ring) -> list[Axes]:
    """(g) The matched disturbances: d1 (on v) in m/s above d2 (on omega) in rad/s.

    For a physics plant d1, d2 are what the unicycle (1)-(3) would call a matched
    disturbance: the true velocities minus the commands held over the period; they
    chatter with the commands and are then drawn as moving mean and envelope.
    """
    del ring
    top, bottom = _stacked(fig, spec)
    effective = traj.params.get("plant.kind", "ideal") != "ideal"
    plot_input(top, traj.t, traj.d1, "$d_1$", "tab:brown")
    plot_input(bottom, traj.t, traj.d2, "$d_2$", "tab:olive")
    top.set_ylabel("$d_1$ [m/s]")
    bottom.set_ylabel("$d_2$ [rad/s]")
    top.set_title("(g) effective disturbances" if effective else "(g) disturbances")
    return [top, bottom]


PANELS: dict[str, Panel] = {
    "trajectory": panel_trajectory,
    "errors": panel_errors,
    "inputs": panel_inputs,
    "orientation": panel_orientation,
    "angular_velocity": panel_angular_velocity,
    "lyapunov": panel_lyapunov,
}

#: Drawn only for a disturbed run (:func:`is_disturbed`).
DISTURBANCE_PANEL: tuple[str, Panel] = ("disturbances", panel_disturbances)


def is_disturbed(traj: Trajectory) -> bool:
    """True when d1 or d2 is nonzero somewhere in the run."""
    return any(
        name in traj.signals and bool(np.any(np.asarray(traj.signals[name]) != 0))
        for name in ("d1", "d2")
    )


def panels_of(traj: Trajectory) -> dict[str, Panel]:
    """The panels drawn for ``traj``: :data:`PANELS`, plus (g) when it is disturbed."""
    panels = dict(PANELS)
    if is_disturbed(traj):
        panels[DISTURBANCE_PANEL[0]] = DISTURBANCE_PANEL[1]
    return panels


def _finish(axes: list[Axes]) -> None:
    for ax in axes:
        ax.grid(True, alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8, loc="best")


def run_figure(traj: Trajectory, ring: Ring, title: str = "") -> Figure:
    """All panels of a closed-loop run on one figure, in the paper's order.

    (a)-(c) on the top row, (d)-(f) below; a disturbed run adds (g) as a fourth column.
    """
    panels = panels_of(traj)
    disturbed = len(panels) > len(PANELS)
    fig = Figure(figsize=(20 if disturbed else 15, 8.5), layout="constrained")
    grid = fig.add_gridspec(2, 4 if disturbed else 3)
    specs = [grid[i // 3, i % 3] for i in range(len(PANELS))]
    if disturbed:
        specs.append(grid[:, 3])
    for spec, draw in zip(specs, panels.values(), strict=True):
        _finish(draw(fig, spec, traj, ring))
    if title:
        fig.suptitle(title)
    settle_legends(fig)
    return fig


def panel_figure(name: str, traj: Trajectory, ring: Ring) -> Figure:
    """One panel of :func:`panels_of` alone on a figure (``<name>.png``)."""
    # fixed margins: a layout engine would cost more than the drawing
    fig = Figure(figsize=(6, 4.5))
    fig.subplots_adjust(left=0.15, right=0.97, bottom=0.12, top=0.92)
    _finish(panels_of(traj)[name](fig, fig.add_gridspec(1, 1)[0], traj, ring))
    settle_legends(fig)
    return fig


def figure_title(result: RunResult) -> str:
    """What the run shows: the scenario's figure label and description, and its name.

    "Fig. 3: VdP reference, d1 = ... (scenario fig3); disturbed: d1, d2 in (g)".
    """
    meta = result.scenario.config.scenario
    name = result.scenario.name
    label, desc = meta.figure, meta.description
    if label and desc and not desc.startswith(label):
        head = f"{label}: {desc}"
    else:
        head = desc or label or name
    title = f"{head} (scenario {name})"
    if is_disturbed(result.trajectory):
        if result.scenario.config.plant.kind != "ideal":
            title += "; (g): true minus commanded velocities"
        else:
            title += "; disturbed run: d1, d2 in (g)"
    return title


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
    ax.quiver(  # the field is the background: a legend may cover some arrows
        gx,
        gy,
        f[..., 0] / norm,
        f[..., 1] / norm,
        color="0.55",
        width=0.002,
        scale=40,
        gid=BACKGROUND,
    )
    draw_ring(ax, ring, label=f"limit cycle r = {rho:g} m")
    ax.plot(traj.x_r, traj.y_r, color="tab:red", lw=1.6, label="VdP trajectory")
    ax.plot(traj.x_r[0], traj.y_r[0], "o", color="tab:red")
    ax.set_aspect("equal")
    ax.set_xlim(cx - span, cx + span)
    ax.set_ylim(cy - span, cy + span)
    ax.set_xlabel("$x_r$ [m]")
    ax.set_ylabel("$y_r$ [m]")
    ax.set_title("Fig. 1: phase portrait of the modified Van der Pol oscillator (14)-(15)")
    _finish([ax])
    settle_legends(fig)
    return fig


def save_run_figures(result: RunResult, out: Path) -> list[Path]:
    """Write the run's PNGs into ``out``: the composite and one file per panel."""
    paths: list[Path] = []
    if result.scenario.config.scenario.kind == "portrait":
        fig = portrait_figure(result)
        paths.append(out / "portrait.png")
        save_figure(fig, paths[-1], dpi=120)
        return paths
    traj = result.trajectory
    fig = run_figure(traj, result.ring, title=figure_title(result))
    paths.append(out / "figure.png")
    save_figure(fig, paths[-1], dpi=110)
    for name in panels_of(traj):
        paths.append(out / f"{name}.png")
        save_figure(panel_figure(name, traj, result.ring), paths[-1], dpi=110)
    return paths
