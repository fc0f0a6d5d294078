"""A run's samples and events as CSV files: what ``ringnav run`` writes and ``animate`` reads."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ringnav.errors import ConfigError
from ringnav.sim.trajectory import SIGNALS, Trajectory


def write_timeseries(traj: Trajectory, path: Path) -> None:
    """CSV with a header row and one row per sample; floats round-trip exactly (%.17g)."""
    # SIGNALS first, in their order; extra signals (e.g. the runtime's estimate) after.
    names = [n for n in SIGNALS if n in traj.signals]
    names += [n for n in traj.signals if n not in SIGNALS]
    data = np.column_stack([np.asarray(traj.signals[n], dtype=np.float64) for n in names])
    np.savetxt(path, data, delimiter=",", header=",".join(names), comments="", fmt="%.17g")


def read_timeseries(path: Path, *, require: tuple[str, ...] = ()) -> dict[str, np.ndarray]:
    """Read a ``timeseries.csv`` back into columns.

    Raises :class:`~ringnav.errors.ConfigError` (field ``timeseries``, one line
    naming the file and what is wrong) for a file that cannot be read, is not
    UTF-8, is empty, has a bad header, lacks a column of ``require``, has no
    samples, or a row that is truncated or not numbers.
    """
    path = Path(path)

    def bad(what: str) -> ConfigError:
        return ConfigError("timeseries", f"{path} {what}; write it again with ringnav run")

    try:
        text = path.read_text("utf-8")
    except UnicodeDecodeError as exc:
        raise bad(f"is not UTF-8 text (byte {exc.start})") from None
    except OSError as exc:
        raise ConfigError("timeseries", f"cannot read {path}: {exc.strerror or exc}") from None
    lines = text.splitlines()
    if not lines or not lines[0].strip():
        raise bad("is empty (no header row)")
    names = lines[0].split(",")
    if not all(n and n == n.strip() for n in names) or len(set(names)) != len(names):
        raise bad(f"has a bad header row {lines[0][:80]!r}")
    missing = [n for n in require if n not in names]
    if missing:
        raise bad(f"has no column {', '.join(missing)}")
    if len(lines) < 2:
        raise bad("has a header but no samples")
    try:
        data = np.loadtxt(lines[1:], delimiter=",", ndmin=2)
    except ValueError:
        data = None
    if data is None or data.shape[1] != len(names):
        raise bad(_first_bad_row(lines, len(names)))
    return {n: data[:, i] for i, n in enumerate(names)}


def _first_bad_row(lines: list[str], width: int) -> str:
    """What is wrong with the first row of ``lines`` (a CSV) that numpy cannot read."""
    for row, line in enumerate(lines[1:], start=2):
        fields = line.split(",")
        if len(fields) != width:
            return f"line {row} has {len(fields)} fields, not {width} (truncated?)"
        for f in fields:
            try:
                float(f)
            except ValueError:
                return f"line {row} holds {f[:40]!r}, not a number"
    return "is not a table of numbers"


def write_events(traj: Trajectory, path: Path) -> None:
    """CSV ``t,kind`` of a run's discrete events (e.g. the Filippov engine's surface events)."""
    lines = ["t,kind", *(f"{ev.t:.17g},{ev.kind}" for ev in traj.events)]
    path.write_text("\n".join(lines) + "\n", "utf-8")
