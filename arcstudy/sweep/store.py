"""Where a sweep's results live on disk, and how they get there without ever being half-written.

Layout of one sweep, ``OUT/<name>/``::

    .lock                                   one writer at a time (``FolderLock``: flock, pid, run token)
    .parts/config.json                      identity of the run in progress (config hash, code, resolved config)
    .parts/part-A-B-<tok>.<table>.arrow     rows of points A..B of one declared table (Arrow IPC file, LZ4,
                                            explicit schema)
    .parts/part-A-B-<tok>.json              index of those points: config hash, run token, each point's
                                            status (traceback), each data file's rows, bytes and CRC-32;
                                            written last, it is what makes the part count
    <table>.parquet                         the final table, rows sorted by point, streamed from the parts
                                            (never held whole in memory)
    manifest.json                           what the report reads: counts, rows per table, provenance

Every file is written to a temporary name in the same folder and moved into place with
``os.replace``, so an interrupted run leaves either the old file or the new one, never a torn one.
What the folder promises as a whole, and how it is tested: docs/reliability.md.
"""

from __future__ import annotations

import errno
import fcntl
import json
import os
import shutil
import socket
import tempfile
import threading
import time
import uuid
import zlib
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
#: The lock file of a sweep folder (never deleted: deleting a lock file races with its next taker).
LOCK_FILE = ".lock"
#: Key of the provenance JSON in the parquet schema metadata (beside pandas' own ``pandas`` key).
METADATA_KEY = b"arcstudy"


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


#: mkstemp creates files 0600; results are meant to be read by others, as ``open`` would allow.
_FILE_MODE = 0o666 & ~_umask()


@contextmanager
def staged(path: Path, replace: bool = True, make_parents: bool = True) -> Iterator[str]:
    """A temporary file in ``path``'s folder, deleted if the block raises (Ctrl-C included). With
    ``replace`` it is moved onto ``path`` by ``os.replace`` when the block ends (readers see the
    old file or the whole new one); otherwise it is left for the caller to move."""
    path = Path(path)
    if make_parents:
        path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        os.chmod(tmp, _FILE_MODE)
        yield tmp
        if replace:
            os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def replacing(path: Path, make_parents: bool = True):
    """``staged`` with ``replace``: the file appears whole at ``path`` when the block ends."""
    return staged(path, True, make_parents)


def atomic_write_bytes(path: Path, data: bytes, make_parents: bool = True, sync_dir: bool = True) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder and ``os.replace``;
    ``sync_dir=False`` leaves the folder's fsync (what makes the rename durable) to the caller's
    next write in the same folder."""
    with replacing(path, make_parents) as tmp, open(tmp, "wb") as handle:
        handle.write(data)
        handle.flush()
        os.fsync(handle.fileno())
    if sync_dir:
        _fsync_dir(Path(path).parent)


def _fsync_dir(folder: Path) -> None:
    """Make a rename in ``folder`` durable (where the filesystem allows a directory to be synced)."""
    try:
        fd = os.open(folder, os.O_RDONLY | os.O_DIRECTORY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def write_json(path: Path, data: Any) -> None:
    """Atomically write ``data`` as indented JSON (``Infinity``/``NaN`` allowed, as Python reads them)."""
    atomic_write_bytes(path, (json.dumps(data, indent=2, sort_keys=False) + "\n").encode())


def read_json(path: Path) -> Any:
    return json.loads(Path(path).read_text(encoding="utf-8"))


def parquet_options(schema: pa.Schema) -> dict[str, Any]:
    """How a sweep's tables and parts are encoded: dictionary pages only for the columns that repeat
    (the point, its coordinates, integers, strings, booleans), plain pages for the study's floats.

    Trying a dictionary on a float column of a trajectory (one distinct value per row) and falling
    back is most of the cost of writing and reading it: restricted, a 1.1-million-row trajectory
    table writes ~6x and reads ~8x faster in CPU, and comes out smaller. The values are unchanged.
    """
    return {"use_dictionary": [field.name for field in schema if not pa.types.is_floating(field.type)]}


class FolderLocked(Exception):
    """Another live process holds the lock of a sweep folder.

    Attributes
    ----------
    folder : Path
    holder : dict
        What the holder wrote in the lock file (``pid``, ``host``, ``started``), possibly empty.
    """

    def __init__(self, folder: Path, holder: Mapping[str, Any]):
        self.folder, self.holder = Path(folder), dict(holder)
        who = f"pid {holder.get('pid', '?')}" + (f" on {holder['host']}" if holder.get("host") else "")
        since = f", since {holder['started']}" if holder.get("started") else ""
        super().__init__(f"{folder}: another sweep ({who}{since}) is writing to this folder; "
                         "wait for it to end, or rerun with --wait to queue behind it")


class FolderLock:
    """One writer per sweep folder: an exclusive ``flock`` on ``OUT/<name>/.lock``.

    The kernel releases the lock when its holder dies (SIGKILL included), so a stale lock cannot
    outlive its process. The file's content names the holder (pid, host, start) and the run's
    ``token``; a worker checks the token before it commits a part (``PartStore.write_part``), so a
    worker that outlived its sweep writes nothing into the next one's folder.

    The descriptor is not inherited by child processes (Python's default), so a worker never holds
    its parent's lock.
    """

    def __init__(self, folder: Path):
        self.folder = Path(folder)
        self.path = self.folder / LOCK_FILE
        self.token = uuid.uuid4().hex
        self._fd: int | None = None

    def holder(self) -> dict:
        """What the lock file says about its holder ({} if unreadable)."""
        try:
            return json.loads(self.path.read_text(encoding="utf-8") or "{}")
        except (OSError, ValueError):
            return {}

    def acquire(self, wait: bool = False, poll: float = 0.5) -> FolderLock:
        """Take the lock; FolderLocked if another process holds it (or, with ``wait``, block until free)."""
        self.folder.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, _FILE_MODE)
        try:
            while True:
                try:
                    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                    break
                except OSError as exc:
                    if exc.errno not in (errno.EAGAIN, errno.EACCES):
                        raise
                    if not wait:
                        raise FolderLocked(self.folder, self.holder()) from None
                    time.sleep(poll)
            record = {"pid": os.getpid(), "host": socket.gethostname(), "token": self.token,
                      "started": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
            os.ftruncate(fd, 0)
            os.pwrite(fd, json.dumps(record).encode(), 0)
        except BaseException:
            os.close(fd)
            raise
        self._fd = fd
        return self

    def release(self) -> None:
        """Give the lock up (the file stays; its content is cleared so that no token stays valid)."""
        if self._fd is None:
            return
        try:
            os.ftruncate(self._fd, 0)
        except OSError:
            pass
        finally:
            os.close(self._fd)  # closing the descriptor releases the flock
            self._fd = None

    def __enter__(self) -> FolderLock:
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()


def lock_token(folder: Path) -> str | None:
    """The token of the run that holds (or last held) the lock of ``folder``; None if none."""
    try:
        return json.loads((Path(folder) / LOCK_FILE).read_text(encoding="utf-8") or "{}").get("token")
    except (OSError, ValueError):
        return None


class SweepAbandoned(Exception):
    """A worker's sweep has ended (its folder is gone or another run holds its lock): commit nothing."""


class CorruptPart(Exception):
    """A part whose data file does not match its index (checksum, size or rows), found while streaming."""

    def __init__(self, part: Part, reason: str):
        super().__init__(f"{part.index_path}: {reason}")
        self.part, self.reason = part, reason


@dataclass
class Part:
    """A committed part, as its index describes it (checked against the files by ``PartStore.scan``)."""

    index_path: Path
    token: str
    points: list[int]
    entries: list[dict]
    files: dict[str, dict]  # table -> {"file", "rows", "bytes", "crc32"}

    @property
    def first(self) -> int:
        return min(self.points)

    @property
    def last(self) -> int:
        return max(self.points)


@dataclass
class Scan:
    """What ``PartStore.scan`` found: the usable parts, and the discarded ones with the reason."""

    parts: list[Part]
    discarded: list[tuple[Path, str]]

    def index(self) -> dict[int, dict]:
        """The finished points' index entries by point (``{"point", "status"[, "error", "traceback"][, "tables"]}``)."""
        entries: dict[int, dict] = {}
        for part in self.parts:
            for entry in part.entries:
                entries[int(entry["point"])] = entry
        return entries


#: Compression of the parts' Arrow IPC buffers. A part is a temporary file that the final table reads
#: once: Arrow's own IPC format is read without decoding (the buffers are the columns), where a
#: parquet part had to be decoded page by page and its values rebuilt. For the trajectories of
#: issue 26's resume (80 parts, 174 MB of columns): written in 0.38 s of CPU instead of 0.61 s
#: (parquet, LZ4), read and checked in 0.14 s instead of 0.70 s, the same size (117 MB; the final
#: tables stay parquet, snappy).
PART_COMPRESSION = "lz4"
#: Suffix of a part's data files.
PART_SUFFIX = ".arrow"
#: Version of the part index layout (an index of another version is discarded, its points rerun).
#: 3: data files in Arrow IPC (2: parquet).
PART_FORMAT = 3
#: Key of a data part's own description in its schema metadata.
PART_METADATA_KEY = b"arcstudy_part"


class PartStore:
    """The ``.parts/`` folder of one sweep: finished points, committed batch by batch.

    A part is self-describing: its index ``part-A-B-<token>.json`` names the config hash and the
    run (``token``) that wrote it, its points with their status, and each data file with its row
    count, size and CRC-32; each data file carries the config hash, token and point range in its
    parquet metadata too. The data files are written first and the index last, each atomically:
    a part counts once its index exists and its files match it.

    Parameters
    ----------
    out_dir : Path
        The sweep's folder ``OUT/<name>/``.
    config_hash : str, optional
        The config whose parts are written and read; parts of another config are foreign.
    token : str, optional
        The run that writes (``FolderLock.token``). With a token, ``write_part`` commits only while
        that run holds the folder's lock, and never creates the parts folder (a sweep that has been
        removed stays removed). Without one (a notebook, a test), it creates the folder.
    """

    def __init__(self, out_dir: Path, config_hash: str | None = None, token: str | None = None):
        self.out_dir = Path(out_dir)
        self.parts_dir = self.out_dir / PARTS_DIR
        self.config_hash, self.token = config_hash, token

    @property
    def identity_path(self) -> Path:
        return self.parts_dir / IDENTITY_FILE

    def read_identity(self) -> dict | None:
        """The identity of the interrupted run whose parts are here, or None; ValueError if torn."""
        try:
            identity = read_json(self.identity_path)
        except FileNotFoundError:
            return None
        if not isinstance(identity, dict):
            raise ValueError(f"{self.identity_path}: not a JSON object")  # noqa: TRY004 -- torn, as a JSON error
        return identity

    def write_identity(self, identity: Mapping[str, Any]) -> None:
        write_json(self.identity_path, dict(identity))

    def prepare(self) -> None:
        """Create the parts folder and remove what interrupted writes left (``*.tmp``)."""
        self.parts_dir.mkdir(parents=True, exist_ok=True)
        for leftover in self.parts_dir.glob(".*.tmp"):
            leftover.unlink(missing_ok=True)

    def part_files(self) -> list[Path]:
        """The index files of the committed parts."""
        return sorted(self.parts_dir.glob("part-*.json")) if self.parts_dir.exists() else []

    def scan(self, accept: set[Path] | None = None, tokens: set[str] | None = None,
             skip: set[Path] | frozenset = frozenset()) -> Scan:
        """The usable parts, each index checked against its files by a stat (no data is read: the
        CRC is checked as the final table streams them, ``stream_table``).

        A part is discarded (with the reason) if its index is unreadable or of another layout, of
        another config (``config_hash``), or if one of its data files is missing or of another size.
        ``accept``/``tokens``: only those index files, or the parts of those runs, count (the
        parts found when a sweep started, and its own); others are discarded as written by a
        sweep that had ended. ``skip``: index files not read again (known already, ``TableStream``).
        """
        parts, discarded = [], []
        for path in self.part_files():
            if path in skip:
                continue
            try:
                data = read_json(path)
                if not isinstance(data, dict) or data.get("format") != PART_FORMAT:
                    raise ValueError("not a part index of this version")
                part = Part(path, str(data["token"]), [int(p) for p in data["points"]], list(data["entries"]),
                            dict(data["files"]))
                if not part.points or len(part.entries) != len(part.points):
                    raise ValueError("no points, or not one entry per point")
            except FileNotFoundError:
                continue  # discarded meanwhile
            except (OSError, ValueError, KeyError, TypeError) as exc:
                discarded.append((path, f"unreadable index ({type(exc).__name__}: {exc})"))
                continue
            if self.config_hash is not None and data.get("config_hash") != self.config_hash:
                discarded.append((path, (f"foreign: written for config {str(data.get('config_hash'))[:12]}, "
                                         f"this one is {self.config_hash[:12]}")))
                continue
            if not ((accept is None and tokens is None) or (accept is not None and path in accept)
                    or (tokens is not None and part.token in tokens)):
                discarded.append((path, "written by a sweep that had already ended"))
                continue
            problem = None
            for name, described in part.files.items():
                try:
                    size = (self.parts_dir / described["file"]).stat().st_size
                except FileNotFoundError:
                    problem = f"its {name} data file {described['file']} is missing"
                    break
                if size != described["bytes"]:
                    problem = f"its {name} data file {described['file']} is torn ({size} bytes, {described['bytes']} written)"
                    break
            if problem:
                discarded.append((path, problem))
                continue
            parts.append(part)
        return Scan(parts, discarded)

    def discard(self, path: Path) -> None:
        """Remove a part: its index first (so that it stops counting), then the data files it names."""
        try:
            data = read_json(path)
            names = [d["file"] for d in data["files"].values()] if isinstance(data, dict) else []
        except (OSError, ValueError, KeyError, TypeError, AttributeError):
            names = []
        Path(path).unlink(missing_ok=True)
        for name in names:
            (self.parts_dir / Path(name).name).unlink(missing_ok=True)

    def remove_orphans(self, parts: Sequence[Part]) -> None:
        """Delete data files no usable index names (a commit interrupted between data and index)."""
        named = {described["file"] for part in parts for described in part.files.values()}
        for path in self.parts_dir.glob("part-*") if self.parts_dir.exists() else []:
            if path.suffix != ".json" and path.name not in named:  # a parquet part of format 2 too
                path.unlink(missing_ok=True)

    def load_index(self) -> dict[int, dict]:
        """The finished points' index entries of the usable parts (``Scan.index``)."""
        return self.scan().index()

    def _check_owner(self) -> None:
        if self.token is None:
            self.parts_dir.mkdir(parents=True, exist_ok=True)
            return
        if not self.parts_dir.is_dir():
            raise SweepAbandoned(f"{self.parts_dir} is gone: its sweep has ended")
        if lock_token(self.out_dir) != self.token:
            raise SweepAbandoned(f"{self.out_dir}: its sweep has ended (another run, or none, holds the lock)")

    def write_part(self, records: Sequence[Mapping[str, Any]], tables: Sequence[tuple[str, Table | None]],
                   coords: Sequence[Column] = ()) -> Path:
        """Commit finished points: each declared table's rows as an Arrow IPC part, then the index.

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

        Raises
        ------
        SweepAbandoned
            The store has a token and its sweep no longer holds the folder's lock.
        """
        self._check_owner()
        indices = [int(record["point"]) for record in records]
        token = self.token or uuid.uuid4().hex
        stem = f"part-{min(indices):07d}-{max(indices):07d}-{token[:8]}"
        described = {"config_hash": self.config_hash, "token": token, "first": min(indices), "last": max(indices)}
        files = {}
        for name, table in tables:
            if table is None:
                continue
            chunks = [record["tables"][name] for record in records if len(record["tables"].get(name, ()))]
            if not chunks:
                continue
            data = part_table(chunks, table, coords)
            data = data.replace_schema_metadata({**(data.schema.metadata or {}),
                                                 PART_METADATA_KEY: json.dumps(described).encode()})
            payload = _ipc_bytes(data)
            file_name = f"{stem}.{name}{PART_SUFFIX}"
            # the folder is synced once, after the index's rename: it makes every rename of the
            # commit durable (a crash before it may keep an index without its data file, which
            # ``scan`` discards: its points run again)
            atomic_write_bytes(self.parts_dir / file_name, payload, make_parents=False, sync_dir=False)
            files[name] = {"file": file_name, "rows": data.num_rows, "bytes": len(payload),
                           "crc32": zlib.crc32(payload)}
        main = tables[0][0]
        entries = []
        for record in records:
            entry: dict[str, Any] = {"point": record["point"], "status": record["status"]}
            if "traceback" in record:
                entry.update(error=record["tables"][main][0]["error"], traceback=record["traceback"])
            undeclared = {name: record["tables"][name] for name, table in tables
                          if table is None and name in record["tables"]}
            if undeclared:
                entry["tables"] = undeclared
            entries.append(entry)
        index = {"format": PART_FORMAT, "config_hash": self.config_hash, "token": token, "points": indices,
                 "files": files, "entries": entries}
        path = self.parts_dir / f"{stem}.json"
        self._check_owner()  # the lock may have changed hands while the data was written
        atomic_write_bytes(path, json.dumps(index).encode(), make_parents=False)
        return path

    def table_parts(self, name: str, parts: Sequence[Part] | None = None) -> list[Part]:
        """The usable parts that hold rows of table ``name``, by their first point."""
        parts = self.scan().parts if parts is None else parts
        return sorted((part for part in parts if name in part.files), key=lambda part: (part.first, part.last))

    def read_part(self, part: Part, name: str) -> pa.Table:
        """The rows of table ``name`` in ``part``, after checking the file's size, CRC-32 and row count
        against the index (``CorruptPart`` otherwise): one read of the file, decoded from memory."""
        described = part.files[name]
        try:
            payload = (self.parts_dir / described["file"]).read_bytes()
        except FileNotFoundError:
            raise CorruptPart(part, f"its {name} data file {described['file']} is missing") from None
        if len(payload) != described["bytes"] or zlib.crc32(payload) != described["crc32"]:
            raise CorruptPart(part, f"its {name} data file {described['file']} does not match its checksum")
        try:
            data = pa.ipc.open_file(pa.BufferReader(payload)).read_all()
        except (pa.ArrowException, OSError) as exc:
            raise CorruptPart(part, f"its {name} data file {described['file']} cannot be decoded: {exc}") from None
        if data.num_rows != described["rows"]:
            raise CorruptPart(part, f"its {name} data file holds {data.num_rows} rows, {described['rows']} written")
        return data

    def stream_table(self, path: Path, name: str, table: Table, coords: Sequence[Column],
                     provenance: Mapping[str, Any], parts: Sequence[Part] | None = None,
                     replace: bool = True) -> tuple[str, int]:
        """Write the final table from its parts, in point order, one part (or one group of parts
        whose point ranges interleave, as after a resume) in memory at a time.

        With ``replace`` (default) the table is moved onto ``path`` when complete; otherwise it is
        left under a temporary name, returned, for the caller to move (several tables together).

        Returns
        -------
        (str, int)
            The file written (``path``, or the temporary name), and its number of rows.

        Raises
        ------
        CorruptPart
            A data file does not match its index; nothing is written (the caller discards the part
            and runs its points again).
        """
        groups: list[list[Part]] = []
        reach = -1
        for part in self.table_parts(name, parts):
            if part.first > reach:
                groups.append([])
            groups[-1].append(part)
            reach = max(reach, part.last)
        schema, metadata = final_schema(table, coords, provenance)
        rows = 0
        with staged(path, replace) as tmp, pq.ParquetWriter(tmp, schema, **parquet_options(schema)) as writer:
            for group in groups:
                chunk = pa.concat_tables(_first_copies([self.read_part(part, name) for part in group]))
                if len(group) > 1:
                    chunk = chunk.sort_by("point")  # stable: a point's rows keep their order
                writer.write_table(chunk.replace_schema_metadata(metadata))
                rows += chunk.num_rows
            if not groups:
                writer.write_table(rows_to_arrow([], table, coords).replace_schema_metadata(metadata))
        return (str(path) if replace else tmp), rows

    def clear(self) -> None:
        """Remove the parts folder (after the table is written, or on ``force``)."""
        shutil.rmtree(self.parts_dir, ignore_errors=True)


def final_schema(table: Table, coords: Sequence[Column], provenance: Mapping[str, Any]) -> tuple[pa.Schema, dict]:
    """(schema, its metadata) of a final table: the declaration's columns, pandas' key (how to
    restore its dtypes, for the schema rather than for one part's data) and the provenance."""
    schema = table.arrow_schema(coords)
    metadata = {**(pandas_metadata(schema) or {}), METADATA_KEY: json.dumps(provenance).encode()}
    return schema.with_metadata(metadata), metadata


class TableStream:
    """The final tables of the declared tables, written while the sweep still runs.

    A part is appended as soon as every point before it is in the table (the *frontier*): the
    saved parts of a resume up to its first missing point at once, the others as the batches
    that precede them finish. At the end only what the last batches committed is left to write,
    so the final assembly, which decodes and encodes every row, overlaps the computation instead
    of following it (issue 26). The file is what ``PartStore.stream_table`` writes from the same
    parts: the same schema, rows and row groups (one per part).

    Only parts of consecutive points that follow each other without overlap are streamed. Anything
    else (parts that interleave or repeat points, as a dask rerun may leave; a part that fails its
    checksum) abandons the stream: ``finish`` then returns None and the caller writes the tables
    from the parts as before, where a corrupt part is discarded and its points run again.
    ``accept``, ``tokens``: which parts count, as for ``PartStore.scan``.
    """

    def __init__(self, store: PartStore, tables: Sequence[tuple[str, Table | None]], coords: Sequence[Column],
                 provenance: Mapping[str, Any], accept: set[Path] | None = None, tokens: set[str] | None = None):
        self.store, self.coords, self.provenance = store, coords, provenance
        self.tables = [(name, table) for name, table in tables if table is not None]
        self.accept, self.tokens = accept, tokens
        self.frontier = 0
        self.known: dict[Path, Part] = {}
        self.written: set[Path] = set()
        self.writers: dict[str, tuple[str, pq.ParquetWriter, dict, list[int]]] = {}
        self.finished: list[str] = []  # the files ``finish`` handed over (removed by ``abandon`` until renamed)
        self.abandoned = False

    def _writer(self, name: str, table: Table):
        if name not in self.writers:
            path = self.store.out_dir / f"{name}.parquet"
            fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
            os.close(fd)
            try:
                os.chmod(tmp, _FILE_MODE)
                schema, metadata = final_schema(table, self.coords, self.provenance)
                writer = pq.ParquetWriter(tmp, schema, **parquet_options(schema))
            except BaseException:
                Path(tmp).unlink(missing_ok=True)
                raise
            self.writers[name] = (tmp, writer, metadata, [0])
        return self.writers[name]

    def advance(self) -> None:
        """Append every part now on disk that continues the tables from the frontier."""
        if self.abandoned:
            return
        try:
            for part in self.store.scan(accept=self.accept, tokens=self.tokens, skip=set(self.known)).parts:
                self.known[part.index_path] = part
            waiting = {}
            for part in self.known.values():
                if part.index_path not in self.written:
                    if part.first < self.frontier or part.first in waiting:  # overlaps what is written
                        raise _NotStreamable()
                    waiting[part.first] = part
            while self.frontier in waiting:
                part = waiting.pop(self.frontier)
                if len(part.points) != part.last - part.first + 1 or len(set(part.points)) != len(part.points):
                    raise _NotStreamable()
                for name, table in self.tables:
                    if name in part.files:
                        data = self.store.read_part(part, name)
                        _, writer, metadata, rows = self._writer(name, table)
                        writer.write_table(data.replace_schema_metadata(metadata))
                        rows[0] += data.num_rows
                self.written.add(part.index_path)
                self.frontier = part.last + 1
        except (_NotStreamable, CorruptPart):
            self.abandon()

    def finish(self, parts: Sequence[Part], total: int) -> dict[str, tuple[str, int]] | None:
        """The streamed tables, ``{table: (temporary file, rows)}``, once ``parts`` (the final scan)
        are all written and hold the ``total`` points; None (the stream abandoned) otherwise."""
        self.advance()
        if self.abandoned or self.frontier != total or {part.index_path for part in parts} != self.written:
            self.abandon()
            return None
        done = {}
        try:
            for name, (tmp, writer, _, rows) in self.writers.items():
                writer.close()
                done[name] = (tmp, rows[0])
                self.finished.append(tmp)
        except BaseException:
            self.abandon()
            raise
        self.writers = {}
        return done

    def abandon(self) -> None:
        """Stop streaming and remove what was written, including the files ``finish`` handed over and
        that are not yet in place (also on Ctrl-C)."""
        self.abandoned = True
        for tmp in self.finished:
            Path(tmp).unlink(missing_ok=True)
        self.finished = []
        for tmp, writer, _, _ in self.writers.values():
            try:
                writer.close()
            except Exception:  # noqa: BLE001,S110 -- the file is removed anyway
                pass
            Path(tmp).unlink(missing_ok=True)
        self.writers = {}


class _NotStreamable(Exception):
    """Parts that a ``TableStream`` cannot append in order (it is abandoned)."""


def _ipc_bytes(data: pa.Table) -> bytes:
    """``data`` as the bytes of an Arrow IPC file, its buffers compressed (``PART_COMPRESSION``)."""
    sink = pa.BufferOutputStream()
    options = pa.ipc.IpcWriteOptions(compression=PART_COMPRESSION, use_threads=False)
    with pa.ipc.new_file(sink, data.schema, options=options) as writer:
        writer.write_table(data)
    return sink.getvalue().to_pybytes()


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


_PANDAS_METADATA: dict[bytes, dict] = {}


def pandas_metadata(schema: pa.Schema) -> dict:
    """The ``pandas`` schema metadata pyarrow writes for a frame of ``schema`` (data-independent;
    kept per schema: the first call imports pandas, ~0.5-1 s, which ``prefetch_pandas_metadata``
    can take off the critical path)."""
    key = schema.remove_metadata().serialize().to_pybytes()
    if key not in _PANDAS_METADATA:
        frame = schema.empty_table().to_pandas()
        _PANDAS_METADATA[key] = dict(pa.Table.from_pandas(frame, schema=schema, preserve_index=False).schema.metadata
                                     or {})
    return dict(_PANDAS_METADATA[key])


def prefetch_pandas_metadata(schemas: Sequence[pa.Schema]) -> threading.Thread:
    """Compute ``pandas_metadata`` of ``schemas`` in a daemon thread (started, returned): while a
    sweep's workers compute, its own process is idle, and the final tables then need not wait for
    the import of pandas."""
    def _work() -> None:
        for schema in schemas:
            try:
                pandas_metadata(schema)
            except Exception:  # noqa: BLE001,S110 -- only a head start: stream_table computes it again if needed
                pass

    thread = threading.Thread(target=_work, name="arcstudy-pandas-metadata", daemon=True)
    thread.start()
    return thread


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
        pq.write_table(table, tmp, **parquet_options(table.schema))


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
