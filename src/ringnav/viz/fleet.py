"""Figures of a fleet run: the paths with footprints and safety discs, gap error, min distance."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Circle

from ringnav.fleet.metrics import SPACING_TOLERANCE_DEG, fleet_series
from ringnav.io.outdir import save_figure
from ringnav.io.results import FleetResult


def fleet_figure(result: FleetResult) -> Figure:
    """Top-down paths (end footprints and safety discs), max gap error and min distance."""
    traj, ring = result.trajectory, result.ring
    sig = traj.signals
    series = fleet_series(traj, ring)
    fig = Figure(figsize=(13.0, 4.6), layout="constrained")
    ax, ax_gap, ax_d = fig.subplots(1, 3, width_ratios=(1.1, 1.0, 1.0))
    a = np.linspace(0.0, 2.0 * np.pi, 400)
    ax.plot(ring.cx + ring.rho * np.cos(a), ring.cy + ring.rho * np.sin(a), "k--", lw=0.8,
            label="ring")  # fmt: skip
    colors = [f"C{i % 10}" for i in range(traj.n_robots)]
    last = np.flatnonzero(np.all(np.isfinite(sig["x"]), axis=0))[-1]
    for i in range(traj.n_robots):
        ax.plot(sig["x"][i], sig["y"][i], color=colors[i], lw=0.8, alpha=0.8)
        ax.plot(sig["x"][i, 0], sig["y"][i, 0], "o", color=colors[i], ms=3)
        x, y, th = sig["x"][i, last], sig["y"][i, last], sig["theta"][i, last]
        ax.add_patch(Circle((x, y), traj.radius, color=colors[i], alpha=0.6))
        if traj.safe_distance is not None:
            ax.add_patch(Circle((x, y), traj.safe_distance / 2.0, fill=False, color=colors[i],
                                lw=0.7, ls=":"))  # fmt: skip
        ax.plot([x, x + 1.5 * traj.radius * np.cos(th)], [y, y + 1.5 * traj.radius * np.sin(th)],
                color="k", lw=0.8)  # fmt: skip
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"{traj.n_robots} robots: paths, final footprints (dotted: safety discs)",
                 fontsize=9)  # fmt: skip
    t = series["t"]
    ax_gap.semilogy(t, np.maximum(series["max_gap_error_deg"], 1e-3), label="robots")
    ax_gap.semilogy(t, np.maximum(series["max_ref_gap_error_deg"], 1e-3), "--",
                    label="references")  # fmt: skip
    ax_gap.axhline(SPACING_TOLERANCE_DEG, color="k", lw=0.8, ls=":", label="$\\pm$2 deg")
    ax_gap.set_xlabel("t [s]")
    ax_gap.set_ylabel("largest |gap error| [deg] (floored at 1e-3)")
    ax_gap.set_title("spacing", fontsize=9)
    ax_gap.legend(fontsize=8)
    ax_d.plot(t, series["min_distance"], label="closest pair")
    ax_d.axhline(2.0 * traj.radius, color="r", lw=0.8, label="collision (2 radius)")
    if traj.safe_distance is not None:
        ax_d.axhline(traj.safe_distance, color="k", lw=0.8, ls=":",
                     label="safe distance 2 (radius + margin)")  # fmt: skip
    ax_d.set_xlabel("t [s]")
    ax_d.set_ylabel("min pairwise distance [m]")
    finite = series["min_distance"][np.isfinite(series["min_distance"])]
    top = float(np.percentile(finite, 95)) if finite.size else 0.0  # one robot: no pair
    ax_d.set_ylim(0.0, max(top, 3.0 * traj.radius) * 1.2)
    title = f"safety ({result.metrics['collisions']} collisions"
    if "body_contacts" in result.metrics:  # the fleet replica: physical contacts too
        title += f", {result.metrics['body_contacts']} body contacts"
    ax_d.set_title(title + ")", fontsize=9)
    ax_d.legend(fontsize=8)
    return fig


def save_fleet_figures(result: FleetResult, folder: Path) -> list[Path]:
    """Write ``fleet.png`` into ``folder``."""
    path = Path(folder) / "fleet.png"
    save_figure(fleet_figure(result), path, dpi=110)
    return [path]
