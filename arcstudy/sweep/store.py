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
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from arcstudy.declare import Column, Table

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


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder and ``os.replace``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.chmod(tmp, _FILE_MODE)
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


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
            ``{"point", "status", "tables": {table: [row, ...]}[, "traceback"]}`` per point.
        tables : list of (name, Table or None)
            The study's tables, its main one first; None for an undeclared one (kept in the index).
        coords : list of Column
            The sweep's coordinate columns.
        """
        indices = [record["point"] for record in records]
        stem = f"part-{min(indices):07d}-{max(indices):07d}"
        self.parts_dir.mkdir(parents=True, exist_ok=True)
        for name, table in tables:
            rows = [row for record in records for row in record["tables"].get(name, [])]
            if table is not None and rows:
                write_table(self.parts_dir / f"{stem}.{name}.parquet", rows_to_arrow(rows, table, coords))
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
        first_part = pq.read_schema(parts[0][2]) if parts else rows_to_arrow([], table, coords).schema
        metadata = {**(first_part.metadata or {}), METADATA_KEY: json.dumps(provenance).encode()}
        schema = table.arrow_schema(coords).with_metadata(metadata)
        path = Path(path)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
        os.close(fd)
        try:
            os.chmod(tmp, _FILE_MODE)
            with pq.ParquetWriter(tmp, schema) as writer:
                for group in groups:
                    chunk = pa.concat_tables([pq.read_table(part) for part in group])
                    if len(group) > 1:
                        chunk = chunk.sort_by("point")  # stable: a point's rows keep their order
                    writer.write_table(chunk.replace_schema_metadata(metadata))
                if not groups:
                    writer.write_table(rows_to_arrow([], table, coords).replace_schema_metadata(metadata))
            os.replace(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise

    def clear(self) -> None:
        """Remove the parts folder (after the table is written, or on ``force``)."""
        shutil.rmtree(self.parts_dir, ignore_errors=True)


def rows_to_frame(rows: Iterable[Mapping[str, Any]], leading: list[str]) -> pd.DataFrame:
    """The table: rows sorted by ``point``; columns ``leading``, then the study's, then status, error.

    The study's columns come in the order of the first row that is not an error row, so that the
    layout does not depend on which point failed.
    """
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
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        os.chmod(tmp, _FILE_MODE)
        pq.write_table(table, tmp)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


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
