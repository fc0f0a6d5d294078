"""The estimator against ground truth, for a runtime run (``estimation.png``)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.figure import Figure

from ringnav.io.outdir import save_figure
from ringnav.viz.figures import draw_ring
from ringnav.viz.layout import settle_legends, shade_stops

if TYPE_CHECKING:  # pragma: no cover
    from ringnav.io.results import RunResult


def save_estimation_figure(result: RunResult, path: Path) -> Path:
    """Three panels: true and estimated paths, position error [m], heading error [rad].

    Shaded spans mark where the runtime's watchdog held the robot stopped.
    """
    tr = result.trajectory
    sig = tr.signals
    t = tr.t
    fig = Figure(figsize=(16, 4.6), layout="constrained")
    axes = fig.subplots(1, 3)
    draw_ring(axes[0], result.ring)
    axes[0].plot(tr.x, tr.y, color="k", lw=1.3, label="ground truth")
    axes[0].plot(sig["x_hat"], sig["y_hat"], color="tab:orange", lw=1.0, ls="--", label="estimate")
    axes[0].set_aspect("equal", adjustable="datalim")
    axes[0].set_xlabel("x [m]")
    axes[0].set_ylabel("y [m]")
    axes[0].set_title("(a) path: truth and odometry + gyro estimate")
    axes[1].plot(t, sig["est_pos_error"], color="tab:red", lw=1.1)
    axes[1].set_xlabel("t [s]")
    axes[1].set_ylabel(r"$\|\hat p - p\|$ [m]")
    axes[1].set_title("(b) position error of the estimate")
    axes[2].plot(t, sig["est_theta_error"], color="tab:purple", lw=1.1)
    axes[2].set_xlabel("t [s]")
    axes[2].set_ylabel(r"$\hat\theta - \theta$ [rad]")
    axes[2].set_title("(c) heading error of the estimate")
    stopped = np.asarray(sig["watchdog"]) > 0.5
    if np.any(stopped):
        for ax in axes[1:]:
            shade_stops(ax, t, stopped)
    for ax in axes:
        ax.grid(True, alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)
    name = result.scenario.name
    label = result.scenario.config.scenario.figure or name
    fig.suptitle(f"{label} (scenario {name}): odometry + gyro estimate against ground truth")
    settle_legends(fig)
    save_figure(fig, path, dpi=110)
    return path
