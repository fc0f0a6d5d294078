"""Figures that put several runs side by side."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.figure import Figure

from ringnav.io.outdir import save_figure
from ringnav.viz.figures import draw_ring, plot_input
from ringnav.viz.layout import settle_legends

if TYPE_CHECKING:  # pragma: no cover
    from ringnav.io.results import PhaseScan, RunResult


def save_comparison(
    results: Sequence[RunResult],
    labels: Sequence[str],
    path: Path,
    window: float = 5.0,
    *,
    title: str = "",
) -> None:
    """Fig. 8 style: (a) the paths, and over the first ``window`` seconds (b) |e1| + |e2|,
    (c) |e3| and (d) omega (moving mean and envelope when it chatters).

    One legend for all panels, below them, so it covers no data.
    """
    fig = Figure(figsize=(19, 5.2), layout="constrained")
    axes = fig.subplots(1, 4)
    draw_ring(axes[0], results[0].ring, color="0.45")
    colors = [f"C{i}" for i in range(len(results))]
    for res, label, color in zip(results, labels, colors, strict=True):
        tr = res.trajectory
        axes[0].plot(tr.x, tr.y, lw=1.2, color=color)
        m = tr.t <= window
        axes[1].plot(tr.t[m], (np.abs(tr.e1) + np.abs(tr.e2))[m], lw=1.2, color=color, label=label)
        axes[2].plot(tr.t[m], np.abs(tr.e3)[m], lw=1.2, color=color)
        plot_input(axes[3], tr.t[m], tr.omega[m], label, color)
    axes[0].set_aspect("equal", adjustable="datalim")
    axes[0].set_xlabel("x [m]")
    axes[0].set_ylabel("y [m]")
    axes[0].set_title("(a) trajectories")
    for ax, text, ylabel in (
        (axes[1], "(b) position error", "$|e_1| + |e_2|$ [m]"),
        (axes[2], "(c) orientation error", "$|e_3|$ [rad]"),
        (axes[3], "(d) turn rate", r"$\omega$ [rad/s]"),
    ):
        ax.set_title(f"{text}, first {window:g} s")
        ax.set_xlabel("t [s]")
        ax.set_ylabel(ylabel)
    for ax in axes:
        ax.grid(True, alpha=0.3)
    handles, names = axes[1].get_legend_handles_labels()
    ring_handle = axes[0].get_lines()[0]
    extra = [(h, n) for h, n in zip(*axes[3].get_legend_handles_labels(), strict=True) if ":" in n]
    fig.legend(
        [ring_handle, *handles, *(h for h, _ in extra)],
        ["ring", *names, *(n for _, n in extra)],
        loc="outside lower center",
        ncols=min(4, 1 + len(names) + len(extra)),
        fontsize=9,
    )
    if title:
        fig.suptitle(title)
    save_figure(fig, path, dpi=110)


def save_phase_scan(scan: PhaseScan, path: Path, paper_omega: float = 12.0) -> None:
    """Peak |omega| and |v| of the circle baseline against its start phase."""
    fig = Figure(figsize=(12, 4.4), layout="constrained")
    axes = fig.subplots(1, 2)
    for d in ("cw", "ccw"):
        axes[0].plot(scan.phase, scan.peak_abs_omega[d], lw=1.3, label=d)
        axes[1].plot(scan.phase, scan.peak_abs_v[d], lw=1.3, label=d)
    axes[0].axhline(paper_omega, color="k", ls=":", label=f"paper ({paper_omega:g} rad/s)")
    axes[0].set_title("(a) peak turn rate")
    axes[1].set_title("(b) peak speed")
    for ax in axes:
        ax.axvline(scan.nearest_phase, color="0.5", ls="--", lw=1, label="robot's polar angle")
        ax.set_xlabel("circle start phase [rad]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    axes[0].set_ylabel(r"peak $|\omega|$ [rad/s]")
    axes[1].set_ylabel("peak $|v|$ [m/s]")
    fig.suptitle("Fig. 4 baseline: peaks against the circle's unstated start phase and direction")
    settle_legends(fig)
    save_figure(fig, path, dpi=110)
