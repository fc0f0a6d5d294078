"""Size, write and read time of a run's time series: timeseries.csv against timeseries.parquet.

Run: ``.venv/bin/python benchmarks/bench_timeseries.py [--out benchmarks/RESULTS-timeseries.md]``
(needs the ``sweep`` extra for pyarrow). The run is a 20 s Fig. 2 run at 1 kHz
(20 001 samples x 17 columns); each write and read is timed ``--repeat`` times,
the best is reported, and every read is checked bit for bit against the run.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path

import numpy as np
import pyarrow

from machine import cpu_model
from ringnav.core.provenance import provenance
from ringnav.drivers.runner import run
from ringnav.io.timeseries import (
    read_timeseries,
    read_timeseries_parquet,
    write_timeseries,
    write_timeseries_parquet,
)
from ringnav.scenarios.loader import load_scenario


def best(repeat: int, call: Callable[[], object]) -> float:
    """The shortest of ``repeat`` wall-clock times of ``call()``, s."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        call()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("benchmarks/RESULTS-timeseries.md"))
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()

    result = run(load_scenario("fig2"))
    traj = result.trajectory
    record = provenance(result.scenario.values)
    n, width = traj.t.size, len(traj.signals)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        csv, parquet = Path(tmp) / "timeseries.csv", Path(tmp) / "timeseries.parquet"
        cases = [
            ("timeseries.csv (%.17g)", csv, lambda: write_timeseries(traj, csv), read_timeseries),
            (
                "timeseries.parquet (pyarrow default: snappy)",
                parquet,
                lambda: write_timeseries_parquet(traj, parquet, record),
                read_timeseries_parquet,
            ),
        ]
        for label, path, write, read in cases:
            t_write = best(args.repeat, write)
            t_read = best(args.repeat, partial(read, path))
            back = read(path)
            exact = all(
                np.array_equal(back[k].view(np.uint64), np.asarray(v).view(np.uint64))
                for k, v in traj.signals.items()
            )
            rows.append((label, path.stat().st_size, t_write, t_read, exact))
    lines = [
        f"# Time series of a 20 s Fig. 2 run at 1 kHz ({n} samples x {width} columns)",
        "",
        f"Best of {args.repeat}. Command: `.venv/bin/python benchmarks/bench_timeseries.py`.",
        "",
        "| file | size [kB] | write [s] | read [s] | reads back bit for bit |",
        "| --- | ---: | ---: | ---: | --- |",
    ]
    lines += [
        f"| {label} | {size / 1000:.0f} | {tw:.3f} | {tr:.3f} | {'yes' if ok else 'NO'} |"
        for label, size, tw, tr, ok in rows
    ]
    lines += [
        "",
        f"Machine: {cpu_model()}, nproc {os.cpu_count()}; Python {record['python']}; "
        f"numpy {record['numpy']}, "
        f"pyarrow {pyarrow.__version__}; ringnav {record['ringnav']} (git {record['git']}).",
        "",
    ]
    args.out.write_text("\n".join(lines), "utf-8")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
