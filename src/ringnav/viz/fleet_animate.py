"""A top-down GIF of a fleet run: every robot's footprint, safety disc, heading and trail."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Circle

from ringnav.io.outdir import locked
from ringnav.io.results import FleetResult
from ringnav.references.ring import Ring
from ringnav.viz.animate import _render
from ringnav.viz.frames import AnimationOptions, AnimationSummary, frame_indices, save_gif


def animate_fleet(
    result: FleetResult, path: Path, options: AnimationOptions | None = None
) -> AnimationSummary:
    """Write ``path`` (GIF): the ring, each robot's footprint (filled), its safety disc
    (dotted: half the safe distance, so two discs touch at the filter's limit), its
    heading and the last ``options.trail`` seconds (default 10 s) of its path."""
    options = options or AnimationOptions()
    traj, ring = result.trajectory, result.ring
    sig, t = traj.signals, traj.t
    frames = frame_indices(t, options)
    trail = options.trail if options.trail is not None else 10.0
    fig = Figure(figsize=(options.size, options.size), dpi=options.dpi)
    x, y = sig["x"], sig["y"]
    ax = _fleet_axes(fig, x, y, ring)
    half = None if traj.safe_distance is None else traj.safe_distance / 2.0
    robots = [_robot_artists(ax, f"C{i % 10}", traj.radius, half) for i in range(traj.n_robots)]
    trails, bodies, heads, discs = (list(a) for a in zip(*robots, strict=True))
    label = ax.text(0.02, 0.97, "", transform=ax.transAxes, fontsize=8, va="top")
    moving: list[Any] = [a for artists in robots for a in artists if a is not None] + [label]
    for artist in moving:
        artist.set_animated(True)  # drawn per frame, not into the blitted background
    off_diagonal = ~np.eye(traj.n_robots, dtype=bool)
    every = max(1, int(np.ceil(t.size / 2000)))

    def update(k: int) -> None:
        start = int(np.searchsorted(t, t[k] - trail))
        for i in range(traj.n_robots):
            xi, yi, th = x[i, k], y[i, k], sig["theta"][i, k]
            trails[i].set_data(x[i, start : k + 1 : every], y[i, start : k + 1 : every])
            bodies[i].center = (xi, yi)
            if discs[i] is not None:
                discs[i].center = (xi, yi)
            tip = 1.6 * traj.radius
            heads[i].set_data([xi, xi + tip * np.cos(th)], [yi, yi + tip * np.sin(th)])
        d = np.hypot(x[:, None, k] - x[None, :, k], y[:, None, k] - y[None, :, k])
        closest = float(np.min(d[off_diagonal])) if traj.n_robots > 1 else float("inf")
        label.set_text(f"t = {t[k]:5.1f} s   closest pair {closest:.2f} m")

    images = _render(fig, ax, moving, update, frames)
    with locked(Path(path).parent):  # atomic (a temporary name), locked against a 2nd writer
        save_gif(images, Path(path), options.fps)
    return AnimationSummary(path=Path(path), frames=len(images), fps=options.fps, body_scale=1.0)


def _fleet_axes(fig: Figure, x: np.ndarray, y: np.ndarray, ring: Ring) -> Axes:
    """Square axes around every robot's path and the ring (dashed), 0.5 m margin."""
    ax = fig.add_axes((0.12, 0.1, 0.85, 0.85))
    finite = np.isfinite(x) & np.isfinite(y)
    lo = min(float(np.min(x[finite])), float(np.min(y[finite])), -ring.rho) - 0.5
    hi = max(float(np.max(x[finite])), float(np.max(y[finite])), ring.rho) + 0.5
    ax.set_xlim(lo, hi)
    ax.set_ylim(lo, hi)
    ax.set_aspect("equal")
    ax.tick_params(labelsize=7)
    ax.set_xlabel("x [m]", fontsize=7)
    ax.set_ylabel("y [m]", fontsize=7)
    a = np.linspace(0.0, 2.0 * np.pi, 300)
    ax.plot(ring.cx + ring.rho * np.cos(a), ring.cy + ring.rho * np.sin(a), "k--", lw=0.6)
    return ax


def _robot_artists(
    ax: Axes, color: str, radius: float, half: float | None
) -> tuple[Any, Circle, Any, Circle | None]:
    """One robot's trail, footprint, heading and safety disc of radius ``half`` (None: none)."""
    (line,) = ax.plot([], [], color=color, lw=0.7, alpha=0.7)
    body = Circle((0.0, 0.0), radius, color=color, alpha=0.7)
    ax.add_patch(body)
    (head,) = ax.plot([], [], color="k", lw=0.8)
    disc = None
    if half is not None:
        disc = Circle((0.0, 0.0), half, fill=False, color=color, lw=0.6, ls=":")
        ax.add_patch(disc)
    return line, body, head, disc
