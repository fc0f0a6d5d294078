"""A run's samples and events as files: what ``ringnav run`` writes and ``animate`` reads.

``timeseries.csv`` (the default) or ``timeseries.parquet`` (``--format parquet``,
needs the ``sweep`` extra) hold one row per sample; both read back bit for bit.
``timeseries.units.json`` (and ``events.units.json`` beside ``events.csv``)
give the unit of every column (:mod:`ringnav.core.units`); the Parquet file carries
them in its schema too, with the provenance record.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ringnav.core.errors import ConfigError
from ringnav.core.jsonio import dumps
from ringnav.core.units import units_of
from ringnav.io.outdir import naming, write_text_atomic
from ringnav.references.base import FloatArray
from ringnav.sim.trajectory import SIGNALS, Trajectory

#: The formats of a run's time series (``ringnav run --format``) and their file names.
FORMATS: dict[str, str] = {"csv": "timeseries.csv", "parquet": "timeseries.parquet"}
#: The units sidecar of ``timeseries.*``.
UNITS_SIDECAR = "timeseries.units.json"


def parse_formats(text: str, field: str = "--format") -> tuple[str, ...]:
    """``"csv"``, ``"parquet"`` or ``"csv,parquet"`` as a tuple of formats (in that order)."""
    names = [n.strip() for n in text.split(",")]
    bad = [n for n in names if n not in FORMATS]
    if bad or not names:
        allowed = ", ".join(FORMATS)
        raise ConfigError(
            field, f"must be {allowed} or both comma-separated (csv,parquet), got {text!r}"
        )
    return tuple(f for f in FORMATS if f in names)


def timeseries_columns(traj: Trajectory) -> dict[str, FloatArray]:
    """The columns of ``timeseries.*``: SIGNALS first, in their order; extra signals after."""
    names = [n for n in SIGNALS if n in traj.signals]
    names += [n for n in traj.signals if n not in SIGNALS]
    return {n: np.asarray(traj.signals[n], dtype=np.float64) for n in names}


def write_timeseries(traj: Trajectory, path: Path) -> None:
    """CSV with a header row and one row per sample; floats round-trip exactly (%.17g)."""
    write_csv(timeseries_columns(traj), path)


def write_csv(columns: Mapping[str, Any], path: Path) -> None:
    """Equal-length float columns as a CSV with a header row (%.17g, read back exactly).

    Every column must have a unit (:func:`~ringnav.core.units.units_of`) before anything is written.
    An :class:`OSError` (a full disk, an I/O fault) names ``path``.
    """
    units_of(columns)
    data = np.column_stack([np.asarray(v, dtype=np.float64) for v in columns.values()])
    with naming(path):
        np.savetxt(path, data, delimiter=",", header=",".join(columns), comments="", fmt="%.17g")


def units_path(path: Path) -> Path:
    """The units sidecar of a table: ``robot_0.csv`` -> ``robot_0.units.json`` (same folder)."""
    return Path(path).with_name(f"{Path(path).stem}.units.json")


def write_table(columns: Mapping[str, Any], path: Path) -> list[Path]:
    """:func:`write_csv` and its units sidecar (:func:`units_path`); returns both paths."""
    write_csv(columns, path)
    write_units(units_path(path), columns)
    return [Path(path), units_path(path)]


def write_timeseries_parquet(
    traj: Trajectory, path: Path, record: Mapping[str, Any] | None = None
) -> None:
    """``timeseries.parquet``: float64 columns with their units and the provenance record."""
    from ringnav.io.parquet import write_parquet

    write_parquet(timeseries_columns(traj), path, record)


def write_units(path: Path, names: Iterable[str]) -> None:
    """A units sidecar: strict JSON ``{column: unit}`` in column order.

    Written through a temporary name and a rename (a study's table sits in no
    staging folder), so an interrupt or a full disk leaves no half-written sidecar.
    """
    write_text_atomic(Path(path), dumps(units_of(names)))


def find_timeseries(run_dir: Path) -> Path:
    """The time series of a run folder: ``timeseries.csv``, else ``timeseries.parquet``.

    Raises :class:`~ringnav.core.errors.ConfigError` (field ``run_dir``) when it has neither.
    """
    for name in FORMATS.values():
        if (Path(run_dir) / name).is_file():
            return Path(run_dir) / name
    raise ConfigError(
        "run_dir",
        f"{run_dir} has no timeseries.csv or timeseries.parquet (write one with ringnav run)",
    )


def read_run_timeseries(run_dir: Path, *, require: tuple[str, ...] = ()) -> dict[str, np.ndarray]:
    """Read the time series of a run folder, whichever format it was written in."""
    path = find_timeseries(run_dir)
    if path.suffix == ".parquet":
        return read_timeseries_parquet(path, require=require)
    return read_timeseries(path, require=require)


def read_timeseries_parquet(path: Path, *, require: tuple[str, ...] = ()) -> dict[str, np.ndarray]:
    """Read a ``timeseries.parquet`` back into float64 columns (bit for bit).

    Raises :class:`~ringnav.core.errors.ConfigError`: the missing-extra line without
    pyarrow, or (field ``timeseries``) one line for a file that is not a
    readable Parquet table, lacks a column of ``require``, has a column that is
    not float64, or has no samples.
    """
    from ringnav.io.parquet import pyarrow

    pyarrow(field="timeseries", feature="reading timeseries.parquet")
    import pyarrow.parquet as pq

    path = Path(path)
    try:
        table = pq.read_table(path)
    except OSError as exc:
        if not path.is_file():
            raise ConfigError("timeseries", f"cannot read {path}: {exc}") from None
        raise _bad(path, f"is not a readable Parquet file ({type(exc).__name__})") from None
    except Exception as exc:  # pyarrow raises several types for a damaged file
        raise _bad(path, f"is not a readable Parquet file ({type(exc).__name__})") from None
    missing = [n for n in require if n not in table.column_names]
    if missing:
        raise _bad(path, f"has no column {', '.join(missing)}")
    if table.num_rows == 0:
        raise _bad(path, "has no samples")
    out = {}
    for name in table.column_names:
        col = table.column(name)
        if str(col.type) != "double" or col.null_count:
            raise _bad(path, f"has a column {name!r} of {col.type}, not float64 numbers")
        out[name] = np.array(col.to_numpy(), dtype=np.float64)
    return out


def _bad(path: Path, what: str) -> ConfigError:
    return ConfigError("timeseries", f"{path} {what}; write it again with ringnav run")


def read_timeseries(path: Path, *, require: tuple[str, ...] = ()) -> dict[str, np.ndarray]:
    """Read a ``timeseries.csv`` back into columns.

    Raises :class:`~ringnav.core.errors.ConfigError` (field ``timeseries``, one line
    naming the file and what is wrong) for a file that cannot be read, is not
    UTF-8, is empty, has a bad header, lacks a column of ``require``, has no
    samples, or a row that is truncated or not numbers.
    """
    path = Path(path)

    def bad(what: str) -> ConfigError:
        return _bad(path, what)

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
    with naming(path):
        path.write_text("\n".join(lines) + "\n", "utf-8")
