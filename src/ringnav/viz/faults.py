"""Figures of the fault study."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.figure import Figure

from ringnav.io.outdir import save_figure

if TYPE_CHECKING:  # pragma: no cover
    from ringnav.results import FaultRow


def save_fault_figure(rows: Sequence[FaultRow], path: Path, *, hold_tolerance: float) -> Path:
    """Per fault: hold error and estimator error against severity rank (1..3).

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
        axes[0].semilogy(rank, [max(r.hold_error, 1e-5) * 100 for r in sel], "o-", label=label)
        axes[1].semilogy(rank, [max(r.est_pos_error_max, 1e-5) * 100 for r in sel], "o-", label=f)
    if base is not None:
        axes[0].axhline(base.hold_error * 100, color="k", ls=":", label="no fault")
        axes[1].axhline(base.est_pos_error_max * 100, color="k", ls=":", label="no fault")
        rho = base.result.ring.rho
        axes[0].axhline(hold_tolerance * rho * 100, color="tab:red", ls="--", label="hold limit")
    axes[0].set_title("max true radius error over the last 5 s [cm]")
    axes[1].set_title("max estimator position error [cm]")
    for ax in axes:
        ax.set_xlabel("severity (1 = mild, 3 = severe)")
        ax.set_xticks([1, 2, 3])
        ax.grid(True, alpha=0.3, which="both")
    axes[0].legend(fontsize=7)
    axes[1].legend(fontsize=7)
    fig.suptitle("Fault study: does the replica still reach and hold the ring?")
    save_figure(fig, path, dpi=110)
    return path


def save_watchdog_figure(row: FaultRow, path: Path) -> Path:
    """Commanded and true speed around a sensor blackout, with the watchdog's stop shaded."""
    tr = row.result.trajectory
    sig = tr.signals
    fig = Figure(figsize=(13, 4.4), layout="constrained")
    axes = fig.subplots(1, 2)
    axes[0].plot(tr.t, tr.v, lw=1.1, label="commanded v [m/s]")
    axes[0].plot(tr.t, sig["v_true"], lw=1.1, label="true v [m/s]")
    axes[1].plot(tr.t, sig["estimate_age"], lw=1.1, color="tab:purple", label="estimate age [s]")
    timeout = row.result.scenario.config.runtime.cmd_vel_timeout
    axes[1].axhline(timeout, color="tab:red", ls="--", label=f"cmd_vel_timeout = {timeout:g} s")
    stopped = np.asarray(sig["watchdog"]) > 0.5
    for ax in axes:
        ax.fill_between(
            tr.t,
            0,
            1,
            where=stopped,
            transform=ax.get_xaxis_transform(),
            color="0.8",
            alpha=0.6,
            label="watchdog stop",
        )
        ax.set_xlabel("t [s]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    sev = row.case.severity
    fig.suptitle(f"Sensor blackout of {sev:g} s: the runtime's watchdog stops the robot")
    save_figure(fig, path, dpi=110)
    return path
