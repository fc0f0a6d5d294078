"""Gather finished chunks into one Parquet table (and a netCDF grid for pure grids)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ringnav.batch.layout import METRICS
from ringnav.errors import require_extra
from ringnav.io.outdir import atomic_path
from ringnav.sweep.chunks import chunk_path
from ringnav.sweep.spec import SweepSpec, table_column


def gather(spec: SweepSpec, out: Path) -> Path:
    """Write ``results.parquet`` from the chunks in order (streamed); return its path.

    The table is written under a temporary name and renamed into place; on any
    error (Ctrl-C included) the temporary file is removed and an earlier
    ``results.parquet`` is left as it was.
    """
    import pyarrow.parquet as pq

    target = out / "results.parquet"
    with atomic_path(target) as tmp:
        writer = None
        try:
            for c in range(spec.n_chunks):
                table = pq.read_table(chunk_path(out, c))
                if writer is None:
                    writer = pq.ParquetWriter(tmp, table.schema)
                writer.write_table(table)
        finally:
            if writer is not None:
                writer.close()
    if spec.pure_grid:
        write_grid(spec, target, out / "results.nc")
    return target


def grid_dataset(spec: SweepSpec, table: Any) -> Any:
    """The results of a pure grid as an ``xarray.Dataset`` with one dimension per field."""
    xr = require_extra("xarray", "sweep", field="sweep")

    dims = [a.name for a in spec.grid]
    shape = spec.shape
    coords = {a.name: table_column(a.name, a.values) for a in spec.grid}
    data: dict[str, Any] = {}
    for name in (*[m for m in METRICS if m != "circulation"], "circulation", "status", "seed"):
        col = table[name].to_numpy()
        data[name] = (dims, np.asarray(col).reshape(shape))
    ds = xr.Dataset(data, coords=coords)
    ds.attrs["base"] = spec.base
    ds.attrs["overrides"] = " ".join(spec.overrides)
    ds.attrs["seed"] = spec.seed
    return ds


def write_grid(spec: SweepSpec, parquet: Path, path: Path) -> None:
    """Write the netCDF grid (h5netcdf engine)."""
    import pyarrow.parquet as pq

    table = pq.read_table(parquet)
    ds = grid_dataset(spec, table)
    for name in ("circulation", "status"):
        ds[name] = ds[name].astype(str)
    with atomic_path(path) as tmp:
        ds.to_netcdf(tmp, engine="h5netcdf")
