"""Figures that put several runs side by side."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.figure import Figure

from ringnav.io.outdir import save_figure
from ringnav.viz.figures import draw_ring

if TYPE_CHECKING:  # pragma: no cover
    from ringnav.results import PhaseScan, RunResult


def save_comparison(
    results: Sequence[RunResult], labels: Sequence[str], path: Path, window: float = 5.0
) -> None:
    """Trajectories, |e1|+|e2| and |e3| over the first ``window`` seconds, inputs (Fig. 8 style)."""
    fig = Figure(figsize=(19, 4.6), layout="constrained")
    axes = fig.subplots(1, 4)
    draw_ring(axes[0], results[0].ring)
    for res, label in zip(results, labels, strict=True):
        tr = res.trajectory
        axes[0].plot(tr.x, tr.y, lw=1.2, label=label)
        m = tr.t <= window
        axes[1].plot(tr.t[m], (np.abs(tr.e1) + np.abs(tr.e2))[m], lw=1.2, label=label)
        axes[2].plot(tr.t[m], np.abs(tr.e3)[m], lw=1.2, label=label)
        axes[3].plot(tr.t[m], tr.omega[m], lw=1.0, label=label)
    axes[0].set_aspect("equal", adjustable="datalim")
    axes[0].set_title("trajectories")
    axes[1].set_title(f"|e1| + |e2| [m], first {window:g} s")
    axes[2].set_title(f"|e3| [rad], first {window:g} s")
    axes[3].set_title(rf"$\omega$ [rad/s], first {window:g} s")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    save_figure(fig, path, dpi=110)


def save_phase_scan(scan: PhaseScan, path: Path, paper_omega: float = 12.0) -> None:
    """Peak |omega| and |v| of the circle baseline against its start phase."""
    fig = Figure(figsize=(12, 4.4), layout="constrained")
    axes = fig.subplots(1, 2)
    for d in ("cw", "ccw"):
        axes[0].plot(scan.phase, scan.peak_abs_omega[d], lw=1.3, label=d)
        axes[1].plot(scan.phase, scan.peak_abs_v[d], lw=1.3, label=d)
    axes[0].axhline(paper_omega, color="k", ls=":", label=f"paper ({paper_omega:g} rad/s)")
    for ax in axes:
        ax.axvline(scan.nearest_phase, color="0.5", ls="--", lw=1, label="robot's polar angle")
        ax.set_xlabel("circle start phase [rad]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    axes[0].set_ylabel("peak |omega| [rad/s]")
    axes[1].set_ylabel("peak |v| [m/s]")
    fig.suptitle("Fig. 4 baseline: peaks against the circle's unstated start phase and direction")
    save_figure(fig, path, dpi=110)
