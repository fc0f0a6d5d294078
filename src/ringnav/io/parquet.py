"""Parquet tables with their units and provenance in the schema (pyarrow, the ``sweep`` extra).

Every field carries its unit (:mod:`ringnav.core.units`) in the field metadata key
``units``; the schema carries the provenance record (:mod:`ringnav.core.provenance`)
as strict JSON in the metadata key ``ringnav.core.provenance``. Floats are stored as
IEEE doubles, so a column reads back bit for bit (NaN included).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ringnav.core.errors import require_extra
from ringnav.core.jsonio import dumps, loads
from ringnav.core.units import unit_of
from ringnav.io.outdir import naming

#: Field metadata key of a column's unit.
UNITS_KEY = b"units"
#: Schema metadata key of the provenance record (strict JSON).
PROVENANCE_KEY = b"ringnav.core.provenance"


def pyarrow(field: str = "--format", feature: str = "Parquet output") -> Any:
    """The ``pyarrow`` module, or the one-line missing-extra error naming ``field``."""
    return require_extra("pyarrow", "sweep", field=field, feature=feature)


def labelled_schema(schema: Any, record: Mapping[str, Any] | None = None) -> Any:
    """``schema`` with every field's unit and (when given) the provenance record."""
    pa = pyarrow()
    fields = [f.with_metadata({UNITS_KEY: unit_of(f.name).encode()}) for f in schema]
    meta = {PROVENANCE_KEY: dumps(record, indent=None).encode()} if record is not None else None
    return pa.schema(fields, metadata=meta)


def arrow_table(columns: Mapping[str, Any], record: Mapping[str, Any] | None = None) -> Any:
    """A ``pyarrow.Table`` of ``columns`` (name -> array), labelled by :func:`labelled_schema`."""
    pa = pyarrow()
    table = pa.table(dict(columns))
    return relabel(table, record)


def relabel(table: Any, record: Mapping[str, Any] | None = None) -> Any:
    """``table`` with its schema replaced by :func:`labelled_schema` (same data)."""
    pa = pyarrow()
    schema = labelled_schema(table.schema, record)
    return pa.Table.from_arrays(table.columns, schema=schema)


def write_parquet(
    columns: Mapping[str, Any], path: Path, record: Mapping[str, Any] | None = None
) -> None:
    """Write ``columns`` to the Parquet file ``path`` (units and provenance in the schema)."""
    pq = require_extra("pyarrow.parquet", "sweep", field="--format", feature="Parquet output")
    table = arrow_table(columns, record)
    with naming(path):  # pyarrow's full-disk error names no file
        pq.write_table(table, path)


def field_units(schema: Any) -> dict[str, str | None]:
    """``{column: unit}`` of a schema written here (a field without one maps to None)."""
    out: dict[str, str | None] = {}
    for f in schema:
        raw = (f.metadata or {}).get(UNITS_KEY)
        out[f.name] = raw.decode() if raw is not None else None
    return out


def schema_provenance(schema: Any) -> Any:
    """The provenance record stored in a schema (None when it has none)."""
    raw = (schema.metadata or {}).get(PROVENANCE_KEY)
    return loads(raw.decode()) if raw is not None else None
