"""Where a sweep's results live on disk, and how they get there without ever being half-written.

Layout of one sweep, ``OUT/<name>/``::

    .parts/config.json               identity of the run in progress (config hash, code, resolved config)
    .parts/part-A-B.<table>.parquet  rows of points A..B of one declared table (Arrow, explicit schema)
    .parts/part-A-B.json             index of those points (status, traceback): written last, it is
                                     what makes the part count
    <table>.parquet                  the final table, rows sorted by point, streamed from the parts
                                     (never held whole in memory; written atomically)
    manifest.json                    what the report reads: counts, provenance, table names

Every file is written to a temporary name in the same folder and moved into place with
``os.replace``, so an interrupted run leaves either the old file or the new one, never a torn one.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections.abc import Iterable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from arcstudy.declare import Column, Table

if TYPE_CHECKING:  # pandas is imported where a frame is made: a worker never needs it (~0.2 s of its start)
    import pandas as pd

PARTS_DIR = ".parts"
IDENTITY_FILE = "config.json"
MANIFEST_FILE = "manifest.json"
#: Key of the provenance JSON in the parquet schema metadata (beside pandas' own ``pandas`` key).
METADATA_KEY = b"arcstudy"


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


#: mkstemp creates files 0600; results are meant to be read by others, as ``open`` would allow.
_FILE_MODE = 0o666 & ~_umask()


@contextmanager
def replacing(path: Path) -> Iterator[str]:
    """A temporary file in ``path``'s folder, moved onto ``path`` by ``os.replace`` when the block
    ends and deleted if it raises (Ctrl-C included): readers see the old file or the whole new one."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        os.chmod(tmp, _FILE_MODE)
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder and ``os.replace``."""
    with replacing(path) as tmp, open(tmp, "wb") as handle:
        handle.write(data)
        handle.flush()
        os.fsync(handle.fileno())


def write_json(path: Path, data: Any) -> None:
    """Atomically write ``data`` as indented JSON (``Infinity``/``NaN`` allowed, as Python reads them)."""
    atomic_write_bytes(path, (json.dumps(data, indent=2, sort_keys=False) + "\n").encode())


def read_json(path: Path) -> Any:
    return json.loads(Path(path).read_text(encoding="utf-8"))


class PartStore:
    """The ``.parts/`` folder of one sweep: finished points, committed batch by batch.

    Parameters
    ----------
    out_dir : Path
        The sweep's folder ``OUT/<name>/``.
    """

    def __init__(self, out_dir: Path):
        self.out_dir = Path(out_dir)
        self.parts_dir = self.out_dir / PARTS_DIR

    @property
    def identity_path(self) -> Path:
        return self.parts_dir / IDENTITY_FILE

    def read_identity(self) -> dict | None:
        """The identity of the interrupted run whose parts are here, or None."""
        return read_json(self.identity_path) if self.identity_path.exists() else None

    def write_identity(self, identity: Mapping[str, Any]) -> None:
        write_json(self.identity_path, dict(identity))

    def part_files(self) -> list[Path]:
        """The index files of the committed parts."""
        return sorted(self.parts_dir.glob("part-*.json")) if self.parts_dir.exists() else []

    def load_index(self) -> dict[int, dict]:
        """The finished points' index entries (``{"point", "status"[, "error", "traceback"][, "tables"]}``).

        ``tables`` holds the rows of undeclared tables, which have no parquet part.
        """
        entries: dict[int, dict] = {}
        for part in self.part_files():
            for entry in read_json(part):
                entries[int(entry["point"])] = entry
        return entries

    def write_part(self, records: Sequence[Mapping[str, Any]], tables: Sequence[tuple[str, Table | None]],
                   coords: Sequence[Column] = ()) -> Path:
        """Commit finished points: each declared table's rows as a parquet part, then the index.

        Parameters
        ----------
        records : list of dict
            ``{"point", "status", "tables": {table: rows}[, "traceback"]}`` per point, in point
            order; ``rows`` is a list of checked row dicts or ``Columns``. A batched evaluation's
            ``Columns`` hold the rows of several consecutive points, given with the first of them.
        tables : list of (name, Table or None)
            The study's tables, its main one first; None for an undeclared one (kept in the index).
        coords : list of Column
            The sweep's coordinate columns.
        """
        indices = [record["point"] for record in records]
        stem = f"part-{min(indices):07d}-{max(indices):07d}"
        self.parts_dir.mkdir(parents=True, exist_ok=True)
        for name, table in tables:
            if table is None:
                continue
            chunks = [record["tables"][name] for record in records if len(record["tables"].get(name, ()))]
            if chunks:
                write_table(self.parts_dir / f"{stem}.{name}.parquet", part_table(chunks, table, coords))
        main = tables[0][0]
        index = []
        for record in records:
            entry: dict[str, Any] = {"point": record["point"], "status": record["status"]}
            if "traceback" in record:
                entry.update(error=record["tables"][main][0]["error"], traceback=record["traceback"])
            undeclared = {name: record["tables"][name] for name, table in tables
                          if table is None and name in record["tables"]}
            if undeclared:
                entry["tables"] = undeclared
            index.append(entry)
        path = self.parts_dir / f"{stem}.json"
        atomic_write_bytes(path, json.dumps(index).encode())
        return path

    def table_parts(self, name: str, committed: set[int] | None = None) -> list[tuple[int, int, Path]]:
        """(first point, last point, path) of the parquet parts of table ``name`` whose index exists."""
        found = []
        for path in sorted(self.parts_dir.glob(f"part-*.{name}.parquet")) if self.parts_dir.exists() else []:
            first, last = (int(n) for n in path.name.split(".")[0].split("-")[1:3])
            if (self.parts_dir / f"part-{first:07d}-{last:07d}.json").exists():
                found.append((first, last, path))
        return sorted(found)

    def stream_table(self, path: Path, name: str, table: Table, coords: Sequence[Column],
                     provenance: Mapping[str, Any]) -> None:
        """Write the final table from its parts, in point order, one part (or one group of parts
        whose point ranges interleave, as after a resume) in memory at a time; atomically."""
        parts = self.table_parts(name)
        groups: list[list[Path]] = []
        reach = -1
        for first, last, part in parts:
            if first > reach:
                groups.append([])
            groups[-1].append(part)
            reach = max(reach, last)
        schema = table.arrow_schema(coords)
        # pandas' key (how to restore its dtypes), for the schema rather than for one part's data
        metadata = {**(pandas_metadata(schema) or {}), METADATA_KEY: json.dumps(provenance).encode()}
        schema = schema.with_metadata(metadata)
        with replacing(path) as tmp, pq.ParquetWriter(tmp, schema) as writer:
            for group in groups:
                chunk = pa.concat_tables(_first_copies([pq.read_table(part) for part in group]))
                if len(group) > 1:
                    chunk = chunk.sort_by("point")  # stable: a point's rows keep their order
                writer.write_table(chunk.replace_schema_metadata(metadata))
            if not groups:
                writer.write_table(rows_to_arrow([], table, coords).replace_schema_metadata(metadata))

    def clear(self) -> None:
        """Remove the parts folder (after the table is written, or on ``force``)."""
        shutil.rmtree(self.parts_dir, ignore_errors=True)


def _first_copies(parts: Sequence[pa.Table]) -> list[pa.Table]:
    """The parts without the rows of points an earlier part already holds (a batch that dask ran
    again after losing its worker commits its points a second time; both copies are the same)."""
    if len(parts) < 2:
        return list(parts)
    kept, seen = [], np.empty(0, np.int64)
    for part in parts:
        points = part.column("point").to_numpy()
        if seen.size:
            part = part.filter(pa.array(~np.isin(points, seen)))
        kept.append(part)
        seen = np.union1d(seen, points)
    return kept


def rows_to_frame(rows: Iterable[Mapping[str, Any]], leading: list[str]) -> pd.DataFrame:
    """The table: rows sorted by ``point``; columns ``leading``, then the study's, then status, error.

    The study's columns come in the order of the first row that is not an error row, so that the
    layout does not depend on which point failed.
    """
    import pandas as pd

    rows = sorted(rows, key=lambda row: row["point"])
    tail = ["status", "error"]
    columns = list(leading)
    for row in sorted(rows, key=lambda row: row.get("status") == "error"):
        columns.extend(key for key in row if key not in columns and key not in tail)
    columns.extend(tail)
    frame = pd.DataFrame.from_records(rows, columns=columns)
    frame["point"] = frame["point"].astype("int64")
    frame["status"] = frame["status"].astype(str)
    frame["error"] = frame["error"].fillna("").astype(str)
    return frame


def rows_to_arrow(rows: Iterable[Mapping[str, Any]], table: Table, coords: Sequence[Column] = ()) -> pa.Table:
    """The declared table: rows sorted by ``point``, columns and types exactly as declared.

    Units and descriptions travel in the field metadata; a value that does not fit its column's
    type raises (the runner has already checked every row, so that would be a bug here).
    NaN of a float column is stored as null, as pandas would.
    """
    rows = sorted(rows, key=lambda row: row["point"])
    schema = table.arrow_schema(coords)
    arrays = [pa.array([row.get(field.name) for row in rows], type=field.type, from_pandas=True)
              for field in schema]
    table_ = pa.Table.from_arrays(arrays, schema=schema)
    # through pandas once more, for its metadata key (dtypes restored on read), same schema and values
    return pa.Table.from_pandas(table_.to_pandas(), schema=schema, preserve_index=False)


def _rows_arrow(rows: Sequence[Mapping[str, Any]], schema: pa.Schema) -> pa.Table:
    """Checked row dicts as an Arrow table of ``schema`` (NaN of a float column as null)."""
    return pa.Table.from_arrays([pa.array([row.get(field.name) for row in rows], type=field.type, from_pandas=True)
                                 for field in schema], schema=schema)


@dataclass
class Columns:
    """Checked columns of one declared table (``Table.conform_columns``), with the sweep's prefix.

    ``prefix`` holds ``point`` and the coordinates: one value each, or arrays of ``n`` when the
    rows belong to several points (a batched evaluation). Turned into Arrow by ``columns_table``
    when the part is written, never into row dicts.
    """

    n: int
    values: dict[str, Any]
    prefix: dict[str, Any]

    def __len__(self) -> int:
        return self.n

    def first(self, name: str) -> Any:
        """The value of column ``name`` in the first row (as a Python scalar)."""
        value = self.prefix.get(name, self.values.get(name))
        if value is None:
            return None
        if isinstance(value, (pa.Array, pa.ChunkedArray)):
            return value[0].as_py()
        item = value if np.ndim(value) == 0 else value[0]
        return item.item() if hasattr(item, "item") else item


def pandas_metadata(schema: pa.Schema) -> dict:
    """The ``pandas`` schema metadata pyarrow writes for a frame of ``schema`` (data-independent)."""
    frame = schema.empty_table().to_pandas()
    return dict(pa.Table.from_pandas(frame, schema=schema, preserve_index=False).schema.metadata or {})


def columns_table(n: int, values: Mapping[str, Any], table: Table, coords: Sequence[Column],
                  prefix: Mapping[str, Any]) -> pa.Table:
    """A declared table's rows from checked columns (``Table.conform_columns``), without a row dict.

    Parameters
    ----------
    n : int
        Number of rows.
    values : dict
        The study's columns, status and error included, as ``Table.conform_columns`` returns them.
    table : Table
    coords : list of Column
        The sweep's coordinate columns.
    prefix : dict
        ``point`` and the coordinates: one value for every row, or an array of ``n`` (the rows of
        several points at once). They win over a study's echo of a coordinate, as in a row.
    """
    arrays = []
    for field in table.arrow_schema(coords):
        value = prefix[field.name] if field.name in prefix else values.get(field.name)
        if field.name == "error" and value is None:
            value = ""
        if value is None:
            arrays.append(pa.nulls(n, field.type))
        elif isinstance(value, (pa.Array, pa.ChunkedArray)):
            arrays.append(value)
        elif np.ndim(value) == 0:
            arrays.append(pa.array(np.full(n, value, dtype=object if isinstance(value, str) else None),
                                   type=field.type, from_pandas=True))
        else:
            arrays.append(pa.array(value, type=field.type, from_pandas=True))
    return pa.Table.from_arrays(arrays, schema=table.arrow_schema(coords))


def part_table(chunks: Sequence[Any], table: Table, coords: Sequence[Column]) -> pa.Table:
    """One part of a declared table from its points' chunks (lists of checked rows, or ``Columns``),
    in order; consecutive row lists become one Arrow table at once."""
    schema = table.arrow_schema(coords)
    pieces, rows = [], []
    for chunk in chunks:
        if isinstance(chunk, Columns):
            if rows:
                pieces.append(_rows_arrow(rows, schema))
                rows = []
            pieces.append(columns_table(chunk.n, chunk.values, table, coords, chunk.prefix))
        else:
            rows.extend(chunk)
    if rows:
        pieces.append(_rows_arrow(rows, schema))
    return pa.concat_tables(pieces).combine_chunks() if len(pieces) > 1 else pieces[0]


def write_rows(path: Path, rows: Sequence[Mapping[str, Any]], table: Table | None, coords: Sequence[Column],
               provenance: Mapping[str, Any]) -> None:
    """Write one table of a sweep: with its declared schema, or (undeclared) as its rows come."""
    if table is None:
        write_table(path, rows_to_frame(rows, ["point", *(c.name for c in coords)]), provenance)
    else:
        write_table(path, rows_to_arrow(rows, table, coords), provenance)


def write_table(path: Path, frame: pd.DataFrame | pa.Table, provenance: Mapping[str, Any] | None = None) -> None:
    """Write a table as parquet, atomically, with ``provenance`` (if any) under the ``arcstudy`` key."""
    table = frame if isinstance(frame, pa.Table) else pa.Table.from_pandas(frame, preserve_index=False)
    if provenance is not None:
        metadata = dict(table.schema.metadata or {})
        metadata[METADATA_KEY] = json.dumps(provenance).encode()
        table = table.replace_schema_metadata(metadata)
    with replacing(path) as tmp:
        pq.write_table(table, tmp)


def read_provenance(path: Path) -> dict:
    """The ``arcstudy`` provenance stored in a table's parquet schema metadata."""
    metadata = pq.read_schema(path).metadata or {}
    return json.loads(metadata[METADATA_KEY])


def scalar(value: Any) -> Any:
    """A study's value as a plain Python scalar (numpy scalars unwrapped); TypeError otherwise."""
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    item = getattr(value, "item", None)
    if item is not None and getattr(value, "ndim", 1) == 0:
        return scalar(item())
    raise TypeError(f"a row value must be a scalar (float, int, str, bool), got {type(value).__name__}")
