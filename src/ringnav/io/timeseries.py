"""A run's samples and events as CSV files: what ``ringnav run`` writes and ``animate`` reads."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ringnav.sim.trajectory import SIGNALS, Trajectory


def write_timeseries(traj: Trajectory, path: Path) -> None:
    """CSV with a header row and one row per sample; floats round-trip exactly (%.17g)."""
    # SIGNALS first, in their order; extra signals (e.g. the runtime's estimate) after.
    names = [n for n in SIGNALS if n in traj.signals]
    names += [n for n in traj.signals if n not in SIGNALS]
    data = np.column_stack([np.asarray(traj.signals[n], dtype=np.float64) for n in names])
    np.savetxt(path, data, delimiter=",", header=",".join(names), comments="", fmt="%.17g")


def read_timeseries(path: Path) -> dict[str, np.ndarray]:
    """Read a ``timeseries.csv`` back into columns."""
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    names = Path(path).read_text("utf-8").splitlines()[0].split(",")
    return {n: data[:, i] for i, n in enumerate(names)}


def write_events(traj: Trajectory, path: Path) -> None:
    """CSV ``t,kind`` of a run's discrete events (e.g. the Filippov engine's surface events)."""
    lines = ["t,kind", *(f"{ev.t:.17g},{ev.kind}" for ev in traj.events)]
    path.write_text("\n".join(lines) + "\n", "utf-8")
