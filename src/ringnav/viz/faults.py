"""Figures of the fault study."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.figure import Figure

from ringnav.io.outdir import save_figure
from ringnav.viz.layout import settle_legends, shade_stops

if TYPE_CHECKING:  # pragma: no cover
    from ringnav.io.results import FaultRow


def save_fault_figure(rows: Sequence[FaultRow], path: Path, *, hold_tolerance: float) -> Path:
    """Per fault: hold error and estimator error [m] against severity rank (1..3).

    ``hold_tolerance`` is the study's limit on the radius error, as a fraction of rho.
    """
    faults = [f for f in dict.fromkeys(r.case.fault for r in rows) if f != "none"]
    base = next((r for r in rows if r.case.fault == "none"), None)
    fig = Figure(figsize=(14, 4.8), layout="constrained")
    axes = fig.subplots(1, 2)
    for f in faults:
        sel = [r for r in rows if r.case.fault == f]
        rank = np.arange(1, len(sel) + 1)
        label = f"{f} ({', '.join(f'{r.case.severity:g}' for r in sel)} {sel[0].case.unit})"
        axes[0].semilogy(rank, [max(r.hold_error, 1e-5) for r in sel], "o-", label=label)
        axes[1].semilogy(rank, [max(r.est_pos_error_max, 1e-5) for r in sel], "o-", label=f)
    if base is not None:
        axes[0].axhline(base.hold_error, color="k", ls=":", label="no fault")
        axes[1].axhline(base.est_pos_error_max, color="k", ls=":", label="no fault")
        rho = base.result.ring.rho
        limit = hold_tolerance * rho
        axes[0].axhline(limit, color="tab:red", ls="--", label=f"hold limit ({limit:.3g} m)")
    axes[0].set_title("(a) does the robot hold the ring?")
    axes[0].set_ylabel("max true radius error, last 5 s [m]")
    axes[1].set_title("(b) how far off is the estimate?")
    axes[1].set_ylabel("max estimator position error [m]")
    for ax in axes:
        ax.set_xlabel("severity rank [-] (1 = mild, 3 = severe)")
        ax.set_xticks([1, 2, 3])
        ax.grid(True, alpha=0.3, which="both")
    for ax in axes:  # one legend per panel, outside: a fault's curve may pass anywhere
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0))
    fig.suptitle("Fault study (exp6 replica): does it still reach and hold the ring?")
    save_figure(fig, path, dpi=110)
    return path


def save_watchdog_figure(row: FaultRow, path: Path) -> Path:
    """Commanded and true speed around a sensor blackout, with the watchdog's stop shaded."""
    tr = row.result.trajectory
    sig = tr.signals
    fig = Figure(figsize=(13, 4.4), layout="constrained")
    axes = fig.subplots(1, 2)
    axes[0].plot(tr.t, tr.v, lw=1.1, label="commanded v")
    axes[0].plot(tr.t, sig["v_true"], lw=1.1, label="true v")
    axes[0].set_ylabel("v [m/s]")
    axes[0].set_title("(a) speed")
    axes[1].plot(tr.t, sig["estimate_age"], lw=1.1, color="tab:purple", label="estimate age")
    axes[1].set_ylabel("estimate age [s]")
    axes[1].set_title("(b) age of the pose estimate")
    timeout = row.result.scenario.config.runtime.cmd_vel_timeout
    axes[1].axhline(timeout, color="tab:red", ls="--", label=f"cmd_vel_timeout = {timeout:g} s")
    stopped = np.asarray(sig["watchdog"]) > 0.5
    for ax in axes:
        shade_stops(ax, tr.t, stopped)
        ax.set_xlabel("t [s]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    sev = row.case.severity
    fig.suptitle(f"Sensor blackout of {sev:g} s: the runtime's watchdog stops the robot")
    settle_legends(fig)
    save_figure(fig, path, dpi=110)
    return path
