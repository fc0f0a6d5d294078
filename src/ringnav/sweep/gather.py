"""Gather finished chunks into one Parquet table (and a netCDF grid for pure grids)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ringnav.batch.layout import METRICS
from ringnav.core.errors import require_extra
from ringnav.core.provenance import netcdf_attributes, provenance
from ringnav.core.units import TEXT, unit_of
from ringnav.io.outdir import atomic_path
from ringnav.io.parquet import relabel
from ringnav.sweep.chunks import chunk_path
from ringnav.sweep.spec import SweepSpec, table_column


def gather(spec: SweepSpec, out: Path, record: Mapping[str, Any] | None = None) -> Path:
    """Write ``results.parquet`` from the chunks in order (streamed); return its path.

    Every column carries its unit and the schema the provenance ``record``
    (default: :func:`ringnav.core.provenance.provenance` of the spec's base
    scenario), as :mod:`ringnav.io.parquet` writes them.

    The table is written under a temporary name and renamed into place; on any
    error (Ctrl-C included) the temporary file is removed and an earlier
    ``results.parquet`` is left as it was.
    """
    import pyarrow.parquet as pq

    if record is None:
        record = provenance(spec.scenario().values)
    target = out / "results.parquet"
    with atomic_path(target) as tmp:
        writer = None
        try:
            for c in range(spec.n_chunks):
                table = relabel(pq.read_table(chunk_path(out, c)), record)
                if writer is None:
                    writer = pq.ParquetWriter(tmp, table.schema)
                writer.write_table(table)
        finally:
            if writer is not None:
                writer.close()
    if spec.pure_grid:
        write_grid(spec, target, out / "results.nc", record)
    return target


def grid_dataset(spec: SweepSpec, table: Any, record: Mapping[str, Any] | None = None) -> Any:
    """The results of a pure grid as an ``xarray.Dataset`` with one dimension per field.

    Every variable and coordinate of a quantity has its CF ``units`` attribute
    (text ones have none); the provenance ``record`` becomes global attributes.
    """
    xr = require_extra("xarray", "sweep", field="sweep")

    dims = [a.name for a in spec.grid]
    shape = spec.shape
    coords = {a.name: table_column(a.name, a.values) for a in spec.grid}
    data: dict[str, Any] = {}
    if "circulation" in table.column_names:
        names: tuple[str, ...] = (*[m for m in METRICS if m != "circulation"], "circulation")
    else:  # a sweep of fleets (ringnav.fleet.batch)
        from ringnav.fleet.batch import EPISODE_METRICS

        names = EPISODE_METRICS
    for name in (*names, "status", "seed"):
        col = table[name].to_numpy()
        data[name] = (dims, np.asarray(col).reshape(shape))
    ds = xr.Dataset(data, coords=coords)
    for name in ds.variables:
        unit = unit_of(str(name))
        if unit != TEXT:
            ds[name].attrs["units"] = unit
    ds.attrs["base"] = spec.base
    ds.attrs["overrides"] = " ".join(spec.overrides)
    ds.attrs["seed"] = spec.seed
    if record is not None:
        ds.attrs.update(netcdf_attributes(record))
    return ds


def write_grid(
    spec: SweepSpec, parquet: Path, path: Path, record: Mapping[str, Any] | None = None
) -> None:
    """Write the netCDF grid (h5netcdf engine), its file image made in memory.

    HDF5 does not survive a failed write: on a full disk h5py raises, then prints
    a traceback for every object it frees and the interpreter crashes at exit
    (SIGSEGV, measured with h5py 3.16 on a full tmpfs). So HDF5 writes into memory
    only, and the image reaches the disk through a plain file write, which fails
    as every other writer does: one :class:`OSError` naming ``path``, and no
    temporary file left (docs/RELIABILITY.md).
    """
    import pyarrow.parquet as pq

    table = pq.read_table(parquet)
    ds = grid_dataset(spec, table, record)
    for name in ("circulation", "status"):
        if name in ds:
            ds[name] = ds[name].astype(str)
    image = ds.to_netcdf(engine="h5netcdf")  # no path: the file's bytes
    with atomic_path(path) as tmp:
        tmp.write_bytes(image)
