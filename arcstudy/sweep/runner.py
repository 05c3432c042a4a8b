"""Run a sweep: points in parallel, each batch committed as it finishes, resumable, reproducible.

The table a sweep writes depends only on its config: rows are sorted by point index, and each
point's row is a pure function of its parameters, whatever the number of workers, the batching or
the interruptions on the way.

Example
-------
>>> from arcstudy.sweep import load_config, run_sweep
>>> result = run_sweep(load_config("configs/paper/fig09-stability.yaml"), "out/report", workers=2)  # doctest: +SKIP
>>> result.table_path, result.status_counts                                                       # doctest: +SKIP
(PosixPath('out/report/fig09-stability/stability.parquet'), {'ok': 71})
"""

from __future__ import annotations

import functools
import gc
import hashlib
import importlib
import json
import logging
import math
import os
import platform
import signal
import subprocess
import sys
import threading
import time
import traceback
import uuid
from collections import Counter
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import closing, contextmanager
from dataclasses import dataclass, field
from datetime import datetime, timezone
from importlib import metadata
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from joblib import Parallel, delayed
from tqdm import tqdm

import arcstudy
from arcstudy.declare import Column, RowSchemaError, Table
from arcstudy.sweep.config import (
    ExperimentConfig,
    Point,
    config_hash,
    coordinate_columns,
    expand,
    resolved_config,
)
from arcstudy.sweep.registry import StudySpec
from arcstudy.sweep.reuse import RESULT_SOURCES_KEY, result_sources, why_not_current
from arcstudy.sweep.store import (
    LOCK_FILE,
    MANIFEST_FILE,
    Columns,
    CorruptPart,
    FolderLock,
    FolderLocked,
    PartStore,
    TableStream,
    prefetch_pandas_metadata,
    read_json,
    scalar,
    staged,
    write_rows,
    write_table,
)
from arcstudy.sweep.threads import one_blas_thread

if TYPE_CHECKING:  # pandas is imported where a frame is made: a worker never needs it (~0.2 s of its start)
    import pandas as pd

#: The status of a point whose study raised (a bug), as opposed to a named physical outcome.
ERROR_STATUS = "error"

BACKENDS = ("loky", "dask")
#: Libraries whose versions go into the provenance (and must match for a result to be reused, D162).
VERSIONED = ("numpy", "scipy", "sympy", "numba", "llvmlite", "pandas", "pyarrow", "joblib", "pydantic", "mujoco")


class SweepError(Exception):
    """A sweep that cannot start (output folder conflict, missing backend…)."""


class OutputConflictError(SweepError):
    """The output folder holds results or parts of a different config."""


class FolderBusyError(SweepError):
    """Another sweep holds the output folder's lock (``FolderLock``)."""


class EnvironmentFault(SweepError):
    """The environment stops the sweep, not its config: a dask scheduler that cannot be reached,
    a store that cannot be repaired. (Disk full, read-only folders: ``OSError`` as raised.)"""


class Terminated(KeyboardInterrupt):
    """SIGTERM (from ``timeout``, SLURM, systemd, ``kill``), raised where Ctrl-C would be so that
    the sweep stops the same way: finished points saved, resumable. See ``handle_sigterm``."""

    signum = signal.SIGTERM


def handle_sigterm() -> None:
    """Make SIGTERM raise ``Terminated`` in the main thread (the CLI calls this; a notebook need not)."""
    def _raise(signum, frame):
        raise Terminated()

    signal.signal(signal.SIGTERM, _raise)


class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C (or SIGTERM) during a sweep; the finished points are saved and a rerun resumes.

    Attributes
    ----------
    out_dir : Path
    done, total : int
        Points saved so far, and in the sweep.
    signum : int
        The signal: SIGINT (Ctrl-C) or SIGTERM.

    complete : bool
        The signal came as the sweep put its tables in place: they and the manifest are complete.
    """

    def __init__(self, out_dir: Path, done: int, total: int, signum: int = signal.SIGINT, complete: bool = False):
        super().__init__(f"{out_dir}: interrupted with {done} of {total} points saved")
        self.out_dir, self.done, self.total, self.signum, self.complete = out_dir, done, total, signum, complete


def signal_number(exc: BaseException) -> int:
    return getattr(exc, "signum", signal.SIGINT)


@contextmanager
def deferred_signals() -> Iterator[None]:
    """Hold SIGINT and SIGTERM back while the block runs (a few renames that must happen together),
    then deliver the first one that came. Only in the main thread (elsewhere, a no-op)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []
    previous = {signum: signal.getsignal(signum) for signum in (signal.SIGINT, signal.SIGTERM)}
    for signum in previous:
        signal.signal(signum, lambda number, frame: caught.append(number))
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
        if caught:
            handler = previous[caught[0]]
            if callable(handler):
                handler(caught[0], None)
            elif handler == signal.SIG_DFL:
                os.kill(os.getpid(), caught[0])


@dataclass
class SweepResult:
    """What a sweep wrote and how it went (``ok`` is False if any point's status is not "ok")."""

    name: str
    study: str
    out_dir: Path
    table_path: Path
    manifest_path: Path
    points: int
    computed: int
    resumed: int
    status_counts: dict[str, int]
    wall_time: float
    workers: int
    config_hash: str
    manifest: dict = field(repr=False, default_factory=dict)
    #: True when the folder's results were current and complete, and nothing ran (``reuse``).
    reused: bool = False
    #: Why an earlier result in the folder was not reused ("" when there was none, or it was).
    rerun_reason: str = ""

    @property
    def failed(self) -> int:
        return sum(count for status, count in self.status_counts.items() if status != "ok")

    @property
    def failures(self) -> dict[str, int]:
        """Counts of the rows whose status is not "ok", by status."""
        return {status: count for status, count in self.status_counts.items() if status != "ok"}

    @property
    def ok(self) -> bool:
        return self.failed == 0

    @property
    def errors(self) -> int:
        """Points whose study raised (status "error"): bugs, not physical outcomes."""
        return self.status_counts.get(ERROR_STATUS, 0)

    def read_table(self) -> pd.DataFrame:
        import pandas as pd

        return pd.read_parquet(self.table_path)


# --- provenance -----------------------------------------------------------------------------------

def _git(*args: str) -> str | None:
    try:
        done = subprocess.run(
            ["git", *args], cwd=Path(arcstudy.__file__).resolve().parent,
            capture_output=True, text=True, timeout=10, check=False,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout.strip() if done.returncode == 0 else None


#: The package whose sources identify the code that computed a sweep (tests point it at a copy).
SOURCE_ROOT = Path(arcstudy.__file__).resolve().parent
#: The files of the package that count as its source.
SOURCE_SUFFIXES = (".py", ".html", ".css", ".js")


def source_digests(root: Path | None = None) -> dict[str, str]:
    """sha256 (16 hex digits) of every source file of the package, by path relative to it.

    Read from the files themselves, so uncommitted changes count.
    """
    root = SOURCE_ROOT if root is None else Path(root)
    return {path.relative_to(root).as_posix(): hashlib.sha256(path.read_bytes()).hexdigest()[:16]
            for path in sorted(root.rglob("*"))
            if path.suffix in SOURCE_SUFFIXES and path.is_file() and "__pycache__" not in path.parts}


def _digest_of(digests: Mapping[str, str]) -> str:
    return hashlib.sha256(json.dumps(dict(digests), sort_keys=True).encode()).hexdigest()[:16]


def code_identity(with_files: bool = False) -> dict[str, Any]:
    """What identifies the code: version, git commit (``"unknown"`` outside a repository), whether the
    tree is dirty, a hash of the package sources and the model-derivation hash.

    ``with_files`` adds the per-file digests (kept with an unfinished sweep's parts, so that a
    refused resume can name the files that changed).
    """
    from arcstudy.model.codegen import derivation_hash  # hashes files; does not import sympy

    commit = _git("rev-parse", "HEAD")
    status = _git("status", "--porcelain", "--untracked-files=no") if commit else None
    digests = source_digests()
    identity = {
        "arcstudy_version": arcstudy.__version__,
        "git_commit": commit or "unknown",
        "git_dirty": None if status is None else bool(status),
        "source_hash": _digest_of(digests),
        "derivation_hash": derivation_hash(),
    }
    if with_files:
        identity["source_files"] = digests
    return identity


def code_changes(old: Mapping[str, Any], new: Mapping[str, Any]) -> list[str]:
    """What differs between the code of two identities, in words (empty when it is the same code)."""
    changes = []
    if old.get("git_commit") != new.get("git_commit"):
        changes.append(f"git commit {str(old.get('git_commit'))[:12]} -> {str(new.get('git_commit'))[:12]}")
    if old.get("source_hash") != new.get("source_hash"):
        before, after = old.get("source_files") or {}, new.get("source_files") or {}
        files = sorted([f"{name} (edited)" for name in before.keys() & after.keys() if before[name] != after[name]]
                       + [f"{name} (added)" for name in after.keys() - before.keys()]
                       + [f"{name} (removed)" for name in before.keys() - after.keys()])
        changes.append("package sources changed" + (f": {', '.join(files)}" if files else
                                                      f" (hash {old.get('source_hash')} -> {new.get('source_hash')})"))
    if old.get("derivation_hash") != new.get("derivation_hash"):
        changes.append(f"model derivation hash {old.get('derivation_hash')} -> {new.get('derivation_hash')}")
    return changes


def library_versions() -> dict[str, str]:
    """Versions of Python and of the numerical libraries (without importing them; read once a process)."""
    return dict(_library_versions())


@functools.lru_cache(maxsize=1)
def _library_versions() -> dict[str, str]:
    versions = {"python": platform.python_version()}
    for name in VERSIONED:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = "not installed"
    return versions


def provenance(config: ExperimentConfig, identity: Mapping[str, Any] | None = None,
               solver: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """What made a table: resolved config and its hash, code, library versions, solver settings.

    ``identity`` is the ``code_identity`` taken when the sweep started (the code its workers ran);
    taken now when None. ``solver``: the study's ``SOLVER_SETTINGS`` as a worker read them
    (``_ready_worker``); read here (importing the study) when None.
    """
    code = {key: value for key, value in (identity or code_identity()).items() if key != "source_files"}
    return {
        "config_hash": config_hash(config),
        "config": resolved_config(config),
        # The robot file and --set overrides a config was composed from (their values are in "config").
        **({"composed_from": config.origin} if config.origin else {}),
        **code,
        "versions": library_versions(),
        "solver": dict(solver) if solver is not None else config.spec.solver_settings(),
    }


# --- running --------------------------------------------------------------------------------------

def _table_row(table: Table | None, row: Mapping[str, Any], prefix: dict[str, Any]) -> dict[str, Any]:
    """A row with the point's prefix: checked against its table's declaration (RowSchemaError if it
    breaks it), or, for an undeclared table, as plain scalars in unchecked columns."""
    values = table.conform(row) if table is not None else {str(key): scalar(value) for key, value in row.items()}
    out = dict(prefix)
    for key, value in values.items():
        out.setdefault(key, value)  # the sweep's own coordinates win over the study's echo of them
    out["error"] = ""
    return out


def _is_columns(value: Any) -> bool:
    """Whether a study handed a table as columns (a mapping of arrays, an Arrow table or batch)."""
    return isinstance(value, Mapping) or hasattr(value, "column_names")


def conform_result(result: Any, spec: StudySpec, prefix: dict[str, Any]) -> dict[str, list[dict[str, Any]] | Columns]:
    """A study's ``{table: rows}``, checked against each table's declaration.

    ``rows`` is a list of row dicts (each checked by ``Table.conform``) or, for a declared table,
    columns: a mapping of equal-length arrays (a single value stands for every row) or a pyarrow
    Table / RecordBatch, checked column-wise by ``Table.conform_columns`` with the same guarantees
    and kept as ``Columns``, never turned into row dicts.

    Raises
    ------
    RowSchemaError
        The study returned something else, a table it does not declare, a row without ``status``,
        an undeclared column or a value of the wrong type, or no row for its main table.
    """
    names = spec.table_names()
    if not isinstance(result, Mapping) or not all(isinstance(rows, list) or _is_columns(rows) for rows in result.values()):
        raise RowSchemaError(f"study {spec.name!r} must return {{table: [row, ...] or columns}}, "
                             f"got {type(result).__name__}")
    unknown = set(result) - set(names)
    if unknown:
        raise RowSchemaError(f"study {spec.name!r} returned undeclared tables {sorted(unknown)}")
    out: dict[str, list[dict[str, Any]] | Columns] = {}
    for name, rows in result.items():
        table = spec.declaration(name)
        if not isinstance(rows, list):
            if table is None:
                raise RowSchemaError(f"table {name!r} is not declared: its rows must be a list of dicts, not columns")
            n, values = table.conform_columns(rows)
            values["error"] = None  # the runner's, as in a row: empty
            out[name] = Columns(n, values, prefix)
            continue
        checked = []
        for row in rows:
            if not isinstance(row, Mapping) or "status" not in row:
                raise RowSchemaError(f"table {name!r}: a row has no 'status'")
            checked.append(_table_row(table, row, prefix))
        out[name] = checked
    if not len(out.get(names[0], ())):
        raise RowSchemaError(f"study {spec.name!r} returned no row for its main table {names[0]!r}")
    return out


def _first_status(rows: list[dict[str, Any]] | Columns) -> str:
    return rows.first("status") if isinstance(rows, Columns) else rows[0]["status"]


def reraise_interrupt(exc: BaseException) -> None:
    """Raise KeyboardInterrupt if ``exc`` is a Ctrl-C in disguise.

    A SIGINT that arrives while a numba kernel runs comes back as ``SystemError: CPUDispatcher(...)
    returned a result with an exception set``, with the KeyboardInterrupt as its context. Caught as
    an ordinary exception it would become an "error" row and the sweep would go on instead of
    stopping to be resumed.
    """
    seen = exc
    while seen is not None:
        if isinstance(seen, KeyboardInterrupt):
            raise KeyboardInterrupt from exc
        seen = seen.__cause__ or seen.__context__


#: The status of a point that ran past ``run.point_timeout``: a result (exit 1), not a bug.
TIMEOUT_STATUS = "timeout"


class PointTimeout(BaseException):
    """A point ran past its time limit (a BaseException, so that a study's ``except Exception``
    cannot swallow it and carry on)."""


@contextmanager
def point_time_limit(seconds: float | None) -> Iterator[None]:
    """Raise ``PointTimeout`` in the block once it has run ``seconds`` (SIGALRM; main thread only).

    The limit is checked whenever the point's code is in Python: a single compiled kernel call is
    not cut short, the point stops when it returns. Elsewhere than in a main thread (a dask
    worker's thread pool), no limit applies.
    """
    if not seconds or threading.current_thread() is not threading.main_thread():
        yield
        return

    def _expired(signum, frame):
        raise PointTimeout(seconds)

    previous = signal.signal(signal.SIGALRM, _expired)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def _timed_out(exc: BaseException) -> bool:
    """Whether ``exc`` is a ``PointTimeout``, or carries one (a numba kernel's SystemError)."""
    seen = exc
    while seen is not None:
        if isinstance(seen, PointTimeout):
            return True
        seen = seen.__cause__ or seen.__context__
    return False


def run_point_tables(spec: StudySpec, options: Any, point: Point, timeout: float | None = None) -> dict[str, Any]:
    """One point's record: ``{"point": i, "status": s, "tables": {table: [row, ...] or Columns}}``.

    The study returns ``{table: [row, ...]}``; each row starts with ``point`` and the sweep
    coordinates and ends with ``status`` and ``error``. A physical outcome (rocked back, lift-off…)
    is the row's ``status``. An exception, or a result that breaks the declaration, is a bug, not
    physics: one main-table row with ``status="error"`` and ``error="<Type>: <message>"``, and the
    record keeps the traceback for the manifest; the sweep goes on. The point's status is that of
    its first main-table row.
    """
    prefix: dict[str, Any] = {"point": point.index, **point.coords}
    main = spec.table_names()[0]
    record: dict[str, Any] = {"point": point.index}
    try:
        try:
            with point_time_limit(timeout):
                result = spec.run(point.robot, point.gait, options if point.options is None else point.options)
        except Exception as exc:
            if _timed_out(exc):  # through a numba kernel, as a SystemError
                raise PointTimeout(timeout) from None
            raise
        out = conform_result(result, spec, prefix)
    except PointTimeout:
        out = {main: [{**prefix, "status": TIMEOUT_STATUS,
                       "error": f"ran past run.point_timeout = {timeout:g} s and was stopped"}]}
    except Exception as exc:  # noqa: BLE001 -- a bug: recorded as status "error", never as physics
        reraise_interrupt(exc)
        out = {main: [{**prefix, "status": ERROR_STATUS, "error": f"{type(exc).__name__}: {exc}"}]}
        record["traceback"] = traceback.format_exc()
    record.update(status=_first_status(out[main]), tables=out)
    return record


#: Column of a ``run_batch`` result naming the position in the chunk of each row's point.
BATCH_INDEX = "batch_index"


def conform_batch(result: Any, spec: StudySpec, points: Sequence[Point]) -> list[dict[str, Any]]:
    """The records of a chunk of points from one ``run_batch`` result ``{table: columns}``.

    Each table is checked column-wise (``Table.conform_columns``) once for the chunk; its
    ``batch_index`` column maps rows to points. The rows of the whole chunk go with its first
    record (they are written to the same part); every record carries its point's status.

    Raises
    ------
    RowSchemaError
        An undeclared table, a table without ``batch_index`` or with one out of order, a point
        without a main-table row, or anything ``conform_columns`` refuses.
    """
    names = spec.table_names()
    if not isinstance(result, Mapping) or names[0] not in result:
        raise RowSchemaError(f"study {spec.name!r}: run_batch must return {{table: columns}} with its main table")
    indices = np.array([point.index for point in points], dtype=np.int64)
    coord_values = {key: np.array([point.coords[key] for point in points]) for key in points[0].coords}
    tables: dict[str, Columns] = {}
    status = None
    for name, columns in result.items():
        table = spec.declaration(name)
        if table is None or not _is_columns(columns):
            raise RowSchemaError(f"study {spec.name!r}: run_batch returned {name!r}, not columns of a declared table")
        columns = {key: columns.column(key) for key in columns.column_names} if hasattr(columns, "column_names") else dict(columns)
        if BATCH_INDEX not in columns:
            raise RowSchemaError(f"table {name!r}: run_batch's columns have no {BATCH_INDEX!r}")
        position = np.asarray(columns.pop(BATCH_INDEX), dtype=np.int64)
        if position.size and (position.min() < 0 or position.max() >= len(points) or np.any(np.diff(position) < 0)):
            raise RowSchemaError(f"table {name!r}: {BATCH_INDEX} must be non-decreasing positions in the chunk")
        n, values = table.conform_columns(columns)
        if n != position.size:
            raise RowSchemaError(f"table {name!r}: {BATCH_INDEX} has {position.size} rows, the columns {n}")
        values["error"] = None
        prefix = {"point": indices[position], **{key: value[position] for key, value in coord_values.items()}}
        tables[name] = Columns(n, values, prefix)
        if name == names[0]:
            starts = np.searchsorted(position, np.arange(len(points)))
            if not np.array_equal(np.unique(position), np.arange(len(points))):
                raise RowSchemaError(f"study {spec.name!r}: run_batch gave some points no {name!r} row")
            column = values["status"]
            status = [column[int(k)].as_py() if hasattr(column, "cast") else str(column[int(k)]) for k in starts]
    records = [{"point": int(index), "status": status[k], "tables": {}} for k, index in enumerate(indices)]
    records[0]["tables"] = tables
    return records


def run_chunk(spec: StudySpec, options: Any, points: Sequence[Point], timeout: float | None = None) -> list[dict[str, Any]]:
    """The records of a chunk of points: one ``run_batch`` call when the study batches with these
    options, else (or if the batch raises, breaks the declaration or runs past ``timeout`` per
    point) point by point, so that a raising point is an error row of its own, a slow one a
    ``timeout`` row, and the others are still results."""
    if len(points) > 1 and spec.batched(options) and all(point.options is None for point in points):
        try:
            with point_time_limit(timeout and timeout * len(points)):
                result = spec.run_batch([(point.robot, point.gait) for point in points], options)
            return conform_batch(result, spec, points)
        except PointTimeout:
            pass
        except Exception as exc:  # noqa: BLE001 -- the point-by-point route says which point it was
            reraise_interrupt(exc)
    return [run_point_tables(spec, options, point, timeout) for point in points]


#: A worker commits its finished points at least this often [s], whatever the batch size, so that
#: an interruption loses at most this much work per worker.
COMMIT_SECONDS = 2.0


#: How often a worker checks that the sweep that started it is alive [s].
WATCH_SECONDS = 0.5
_watched: set[int] = set()


def watch_parent(parent: int | None) -> None:
    """In a worker process started by the sweep process ``parent``: end this process as soon as
    ``parent`` is gone (killed, SIGKILL included), from a daemon thread polling ``os.getppid``.

    A no-op in the sweep's own process (one worker), and where the parent is someone else (a dask
    worker's nanny, a remote cluster): there the lock token stops what an orphan would commit.
    A point inside one compiled kernel call holds the interpreter until the call returns; the
    process ends then.
    """
    if parent is None or parent == os.getpid() or os.getppid() != parent or parent in _watched:
        return
    _watched.add(parent)

    def _watch() -> None:
        while os.getppid() == parent:
            time.sleep(WATCH_SECONDS)
        os._exit(70)  # the sweep is gone: its work is nobody's

    threading.Thread(target=_watch, name="arcstudy-parent-watch", daemon=True).start()


def _run_batch(spec: StudySpec, options: Any, points: Sequence[Point], folder: Path, coords: Sequence[Column],
               commit_seconds: float, owner: tuple[str | None, str | None] = (None, None),
               parent: int | None = None, timeout: float | None = None) -> list[dict[str, Any]]:
    """Run a batch in a worker, committing a part every ``commit_seconds`` of work and at its end.

    ``owner`` is (config hash, lock token) of the sweep: the parts carry them, and are committed
    only while that sweep holds the folder's lock. ``parent``: the sweep's process id (the worker
    ends with it, ``watch_parent``). ``timeout``: seconds per point (``run.point_timeout``).

    Returns the ``{"point", "status"}`` of each point (the rows are in the part files).
    """
    watch_parent(parent)
    # a batch is _run_here's one batch: a part every commit_seconds, the rest at its end (also on
    # Ctrl-C in this process: what is finished is kept)
    ran = _run_here([points], spec, options, folder, coords, commit_seconds, owner, timeout=timeout)
    return [status for batch in ran for status in batch]


def _run_here(batches: Sequence[Sequence[Point]], spec: StudySpec, options: Any, folder: Path,
              coords: Sequence[Column], commit_seconds: float, owner: tuple[str | None, str | None] = (None, None),
              parent: int | None = None, timeout: float | None = None) -> Iterator[list[dict[str, Any]]]:
    """One worker, automatic batches: the batches run in this process one after another, and their
    points are committed together, a part every ``commit_seconds`` of work (``_run_batch``'s bound on
    what an interruption loses), where two batches are not consecutive (a resume's gap: a part is a
    run of consecutive points) and at the end, instead of a part at the end of every batch.

    With one worker the batches balance nothing; they pace the progress bar and the streaming of
    the final table. Their guided sizes (D381) made ~20 more batches of a sweep's tail, each a part
    of four fsyncs, a checksum and a parquet row group: ~8 ms a part, more than a simulation point's
    runner overhead (D460). Yields each batch's ``{"point", "status"}`` as it finishes, committed or
    not; what is not committed yet is committed when the generator is closed or raises (Ctrl-C
    here or in the caller between two batches)."""
    del parent  # this process is the sweep's own: nothing to watch
    store = PartStore(folder, *owner)
    tables = [(name, spec.declaration(name)) for name in spec.table_names()]
    chunk = BATCH_CHUNK if spec.batched(options) else 1
    pending: list[dict[str, Any]] = []
    started, last = time.monotonic(), None
    try:
        for points in batches:
            if not points:
                continue
            if pending and points[0].index != last + 1:
                store.write_part(pending, tables, coords)
                pending, started = [], time.monotonic()
            ran: list[dict[str, Any]] = []
            with one_blas_thread():  # once a batch, as in a worker (sweep.threads)
                for first in range(0, len(points), chunk):
                    records = run_chunk(spec, options, points[first:first + chunk], timeout)
                    pending += records
                    ran += records
                    if time.monotonic() - started >= commit_seconds:
                        store.write_part(pending, tables, coords)
                        pending, started = [], time.monotonic()
            last = points[-1].index
            yield [{"point": record["point"], "status": record["status"]} for record in ran]
    finally:  # the end, Ctrl-C, or the caller closing the generator: what is finished is kept
        if pending:
            store.write_part(pending, tables, coords)


#: Points per ``run_batch`` call of a batched study (~25 ms of vectorised work for the stability
#: map: long enough to amortise the call, short against ``COMMIT_SECONDS``).
BATCH_CHUNK = 512


def _batches(points: Sequence[Point], size: int | Callable[[int], int]) -> list[list[Point]]:
    """Batches of at most ``size`` points, each a run of consecutive point indices: after a resume
    the missing points have gaps, and a batch across a gap would write a part whose range
    interleaves with saved parts, which the final table must then merge and sort, not stream.

    ``size`` may be a function of the points not yet in a batch (``guided_size``): the batches then
    shrink towards the end of the sweep."""
    batches: list[list[Point]] = []
    limit = size(len(points)) if callable(size) else size
    for left, point in zip(range(len(points), 0, -1), points):
        if batches and len(batches[-1]) < limit and batches[-1][-1].index + 1 == point.index:
            batches[-1].append(point)
        else:
            limit = size(left) if callable(size) else size
            batches.append([point])
    return batches


def _auto_batch_size(missing: int, workers: int, cap: int = 256) -> int:
    # ~8 tasks per worker balances the load. At most 256 points per task: a stability point takes
    # ~0.5 ms, so smaller tasks spend their time on dispatch and on committing part files (16 per
    # task gave a 2-worker efficiency of 0.75-0.78); what an interruption loses stays small
    # (256 x 0.5 ms), and slow studies have few points, hence small tasks anyway. A batched study
    # (~0.05 ms a point) takes ``cap`` = 8 chunks per task, for the same reasons.
    return max(1, min(cap, math.ceil(missing / (workers * 8))))


def guided_size(workers: int, cap: int, smallest: int = 1) -> Callable[[int], int]:
    """The size of the next batch when ``left`` points are not yet in one: ``_auto_batch_size`` of
    what is left (an eighth of a worker's share of it, at most ``cap``), at least ``smallest``.

    The first batch is the size one would choose for the whole sweep; the later ones shrink as the
    sweep nears its end (guided self-scheduling), so that the last batches are short and the
    workers finish together instead of one waiting for another's last long batch (40 terrain points
    of 0.9-3 CPU-s on 2 workers in batches of 3: a batch was 3-9 s, now the last ones are single
    points). ``smallest`` keeps batches of fast points long enough to amortise their dispatch and
    part file."""
    return lambda left: max(smallest, _auto_batch_size(left, workers, cap))


def smallest_batch(spec: StudySpec, options: Any, cap: int) -> int:
    """The smallest batch the guided sizes go down to: one point for a study that simulates (its
    points take tenths of a second and more, a part file milliseconds), ``cap // 16`` otherwise
    (stability points of ~0.5 ms: 16 in a batch, ~10 ms, against a part file's few ms)."""
    return 1 if spec.needed_kernels(options) else max(1, cap // 16)


class CodeChangedError(OutputConflictError):
    """The unfinished parts of this config were computed by other code (commit, sources, model)."""


def _check_output(store: PartStore, manifest_path: Path, digest: str, force: bool,
                  current_code: Mapping[str, Any] | None = None) -> None:
    """OutputConflictError or CodeChangedError if the folder holds another config's results or parts,
    or parts of other code than ``current_code`` (``code_identity(with_files=True)``, taken if None)."""
    try:
        identity = store.read_identity()
    except ValueError:
        identity = None  # torn: run_sweep says so and starts the parts afresh
    if identity is not None and identity.get("config_hash") != digest:
        if not force:
            raise OutputConflictError(
                f"{store.out_dir}: holds unfinished parts of a different config "
                f"(hash {str(identity.get('config_hash', '?'))[:12]}, this one {digest[:12]}); "
                "rerun with --force to discard them, or choose another --out or name"
            )
    elif identity is not None and not force:
        changes = code_changes(identity, current_code if current_code is not None else code_identity(with_files=True))
        if changes:
            raise CodeChangedError(
                f"{store.out_dir}: its saved points were computed by other code ({'; '.join(changes)}); "
                "resuming would mix two versions in one table. Rerun with --force to resume anyway "
                f"(the manifest records both), or delete {store.parts_dir} to start afresh"
            )
    if manifest_path.exists() and not force:
        try:
            old = read_json(manifest_path).get("config_hash")
        except (ValueError, AttributeError):
            old = None
        if old != digest:
            raise OutputConflictError(
                f"{store.out_dir}: holds results of a different config "
                f"(hash {str(old)[:12]}, this one {digest[:12]}); "
                "rerun with --force to overwrite them, or choose another --out or name"
            )


def check_output(config: ExperimentConfig, out_dir: str | Path, force: bool = False, wait: bool = False,
                 identity: Mapping[str, Any] | None = None) -> Path:
    """The sweep's folder ``out_dir/<name>``; OutputConflictError if it holds another config's results,
    FolderBusyError if another sweep is writing to it (unless ``wait``). ``identity``: the
    ``code_identity(with_files=True)`` to compare saved parts with (taken if None)."""
    folder = Path(out_dir) / config.name
    if not wait:
        _probe_lock(folder)
    _check_output(PartStore(folder), folder / MANIFEST_FILE, config_hash(config), force, identity)
    return folder


def _probe_lock(folder: Path) -> None:
    """FolderBusyError if another process holds the folder's lock (taken and given back at once)."""
    if not (folder / LOCK_FILE).exists():
        return
    try:
        FolderLock(folder).acquire().release()
    except FolderLocked as exc:
        raise FolderBusyError(str(exc)) from None


def _distributed():
    try:
        import distributed
    except ImportError:
        raise SweepError(
            "backend 'dask' needs the 'distributed' package: pip install 'arcstudy[dask]'"
        ) from None
    return distributed


#: The dask settings of the workers of a local cluster (``_dask_client``; docs/cluster.md gives them
#: as environment variables for ``dask worker``, D383): without the statistical profiler (a sample
#: of the running task's stack every 10 ms) and with the event loop's tick and the system monitor
#: slowed from 20 ms and 0.5 s, an idle worker's own CPU falls from ~5 % of a core to ~1 %, and a
#: worker running a task from ~8 % to ~3 %: CPU its neighbour on the same cores gets back.
#: They feed only the dashboard, which a sweep's cluster does not start.
DASK_WORKER_CONFIG = {"distributed.worker.profile.enabled": False, "distributed.admin.tick.interval": "1s",
                      "distributed.admin.system-monitor.interval": "5s"}


def _dask_client(scheduler: str | None, workers: int):
    """A dask client: of the scheduler at ``scheduler``, or of a local cluster of ``workers``
    processes (``DASK_WORKER_CONFIG``). EnvironmentFault if the scheduler cannot be reached (before
    anything is written)."""
    distributed = _distributed()
    if not scheduler:
        import dask

        with dask.config.set(DASK_WORKER_CONFIG):
            return distributed.Client(n_workers=workers, threads_per_worker=1, processes=True,
                                      dashboard_address=None)
    try:
        return distributed.Client(scheduler)
    except (OSError, TimeoutError) as exc:
        raise EnvironmentFault(f"cannot reach the dask scheduler at {scheduler} ({type(exc).__name__}: {exc}); "
                               "start it, or check the address given to --scheduler") from None


def _results(batches: list[list[Point]], spec: StudySpec, options: Any, folder: Path, coords: Sequence[Column],
             workers: int, backend: str, client: Any, task: Mapping[str, Any],
             part_per_batch: bool = False) -> Iterator[list[dict[str, Any]]]:
    """``{"point", "status"}`` of each batch's points as the batch finishes (in no particular order);
    the workers commit the parts themselves. ``task``: the keyword arguments of ``_run_batch``
    beyond the batch (owner, parent, timeout). One loky worker runs the batches here
    (``_run_here``: a part every ``COMMIT_SECONDS``, not one a batch) unless ``part_per_batch``
    (a batch size asked for: points per task and per part file)."""
    if not batches:
        return
    if backend == "loky" and workers == 1 and not part_per_batch:
        yield from _run_here(batches, spec, options, folder, coords, COMMIT_SECONDS, **task)
        return
    if backend == "loky":
        tasks = (delayed(_run_batch)(spec, options, batch, folder, coords, COMMIT_SECONDS, **task) for batch in batches)
        yield from Parallel(n_jobs=workers, backend="loky", return_as="generator_unordered")(tasks)
        return
    distributed = _distributed()
    futures = []
    try:
        # One future per batch, followed as each finishes: the progress bar moves per batch, and a
        # batch whose worker is lost is rerun by the scheduler on another worker (its future then
        # completes there; points it had committed before are written once, see store). The
        # arguments go with each task, not scattered: scattered data dies with its worker.
        futures = [client.submit(_run_batch, spec, options, batch, folder, coords, COMMIT_SECONDS, **task,
                                 key=f"arcstudy-batch-{batch[0].index}-{uuid.uuid4().hex[:8]}")
                   for batch in batches]
        for future in distributed.as_completed(futures, loop=client.loop):  # not the default client's
            yield future.result()
    finally:
        if futures:
            client.cancel(futures)


def _ready_worker(spec: StudySpec, options: Any, parent: int | None = None) -> tuple[int, dict | None]:
    """In a worker, before its first batch: import the study and load its kernels (``_warm_up`` as
    in a process of its own), find the BLAS libraries (``one_blas_thread``), then freeze what is
    loaded out of the garbage collector's reach. Returns the worker's process id and the study's
    ``SOLVER_SETTINGS`` (None if its import failed), which the sweep's provenance takes from here
    rather than importing the study itself (``_first_ready``).

    The freeze keeps the collector from walking numba's and the study's long-lived objects at each
    full collection and, above all, when the worker ends: tearing down a worker that had loaded the
    kernels took ~1 s per worker (loaded 2-core machine; ~0.1 s frozen), and the sweep waits for
    its workers to end (issue 26). A failure here is left for the points to report.
    """
    watch_parent(parent)
    settings = None
    try:
        _warm_up(spec, options, workers=1)
        settings = spec.solver_settings()  # imports the study's module
        one_blas_thread()
    except Exception:  # noqa: BLE001,S110 -- the first point raises it again, as an error row
        pass
    gc.freeze()
    return os.getpid(), settings


def _first_ready(starting: Iterator[tuple[int, dict | None]] | None) -> dict | None:
    """The solver settings the first loky worker to be ready read (``_ready_worker``), or None
    (no loky workers, or its import failed: the sweep process then imports the study itself).

    A sweep of several workers runs no point in its own process: importing the study there only for
    its settings (the simulation study: scipy.optimize, ~0.5 CPU-s) took CPU from the workers as they
    started, at every sweep and every resume (D461)."""
    if starting is None:
        return None
    for _, settings in starting:
        return settings
    return None


def _start_workers(spec: StudySpec, options: Any, workers: int, backend: str, client: Any = None,
                   parent: int | None = None) -> Iterator[tuple[int, dict | None]] | list | None:
    """Start the loky workers now, each loading the study (``_ready_worker``), so that their start-up
    overlaps what the sweep process still does before the first batch (the provenance, the
    schemas); ``_results`` then runs on the same workers (joblib reuses the executor of the same
    size). None with one loky worker (points run in this process).

    On dask (``client``): one ``_ready_worker`` task pinned to each worker the scheduler knows now
    (the study imported, its kernels loaded, the garbage collector's view frozen), ahead of any
    batch (a higher priority), instead of the first batch of each worker paying the imports. Its
    futures are returned, to be held until the batches are done (a released future's task may be
    forgotten before it runs) and never waited for (a worker lost before it ran its task would hold
    it forever). A worker that joins later imports with its first batch."""
    if backend == "dask":
        if client is None:
            return None
        return [client.submit(_ready_worker, spec, options, parent, workers=[address], allow_other_workers=False,
                              pure=False, priority=1, key=f"arcstudy-ready-{uuid.uuid4().hex[:12]}")
                for address in client.scheduler_info().get("workers", {})]
    if workers < 2:
        return None
    parallel = Parallel(n_jobs=workers, backend="loky", return_as="generator_unordered")
    return parallel(delayed(_ready_worker)(spec, options, os.getpid()) for _ in range(workers))


def _workers_ready(starting: Iterator[tuple[int, dict | None]] | None, abort: bool = False) -> None:
    """Wait for the loky workers ``_start_workers`` started (or, ``abort``, stop waiting: on Ctrl-C)."""
    if starting is None:
        return
    if abort:
        starting.close()
        return
    with closing(starting):
        for _ in starting:
            pass


def _release(client: Any, futures: list) -> None:
    """Cancel dask futures (the workers' readying tasks: done by now, or never to run)."""
    if client is not None and futures:
        try:
            client.cancel(futures)
        except Exception:  # noqa: BLE001,S110 -- a closed client has nothing left to cancel
            pass
        futures.clear()


def _warm_up(spec: StudySpec, options: Any, workers: int = 1) -> None:
    """Compile (or load) the numba kernels the study's points need, once here rather than in every
    cold worker: what its spec names (``StudySpec.warm``)."""
    spec.warm(options, workers)


@contextmanager
def cold_start_messages(enabled: bool = True):
    """``arcstudy.print_cold_start`` for the block (``run_sweep``'s, with progress on)."""
    handler = arcstudy.print_cold_start() if enabled else None
    try:
        yield
    finally:
        if handler is not None:
            logging.getLogger(arcstudy.COLD_START_LOGGER).removeHandler(handler)


def _say(line: str) -> None:
    print(f"warning: {line}", file=sys.stderr, flush=True)


#: A part whose data is found corrupt while the final table streams is discarded and its points run
#: again; after this many rounds the store is beyond repair (EnvironmentFault).
REPAIR_ROUNDS = 3


def run_sweep(config: ExperimentConfig, out_dir: str | Path, workers: int | None = None,
              backend: str = "loky", scheduler: str | None = None, progress: bool = True,
              force: bool = False, batch_size: int | None = None, reuse: bool = True, wait: bool = False,
              point_timeout: float | None = None, say: Callable[[str], None] | None = None,
              identity: Mapping[str, Any] | None = None) -> SweepResult:
    """Run every point of ``config`` and write its table and manifest under ``out_dir/<name>/``.

    Parameters
    ----------
    config : ExperimentConfig
        From ``load_config``.
    out_dir : str or Path
        Parent folder; the sweep writes to ``out_dir/<config.name>/``.
    workers : int, optional
        Worker processes; default ``config.run.workers`` or 1. With 1, points run in this process.
    backend : {"loky", "dask"}
        ``"dask"`` runs on a dask.distributed cluster (``scheduler`` address, or a local one with
        ``workers`` processes); needs the ``distributed`` package.
    scheduler : str, optional
        Address of a running dask scheduler (``tcp://host:8786``).
    progress : bool
        Show a progress bar on stderr (only when stderr is a terminal).
    force : bool
        Discard the parts and results of another config in this folder; resume the parts of this
        config even when other code computed them (the manifest then lists what changed).
    batch_size : int, optional
        Points per task and per part file; default ``config.run.batch_size`` or automatic.
    reuse : bool
        Return the folder's results without running anything when they are complete and current
        (same config and robot, same code and libraries: ``sweep.reuse.why_not_current``); never
        with ``force``.
    wait : bool
        If another sweep holds the folder's lock, wait for it instead of raising FolderBusyError.
    point_timeout : float, optional
        Seconds one point may run before it becomes a ``timeout`` row; default
        ``config.run.point_timeout``.
    say : callable, optional
        Receives one line per repair (a part discarded, and why); default: a warning on stderr.
    identity : mapping, optional
        ``code_identity(with_files=True)`` of the running code, if the caller has it (the CLI takes
        it once for all its configs); taken here otherwise.

    Returns
    -------
    SweepResult

    Raises
    ------
    FolderBusyError
        Another process is sweeping into this folder (and ``wait`` is False).
    OutputConflictError
        The folder holds parts or results of a different config and ``force`` is False.
    CodeChangedError
        Its unfinished parts were computed with another git commit, other package sources (a
        dirty tree counts) or another model derivation, and ``force`` is False.
    EnvironmentFault
        The dask scheduler cannot be reached, or the store cannot be repaired.
    OSError
        The folder cannot be written (disk full, read-only, permissions); the points committed
        before are kept and a rerun resumes.
    SweepInterrupted
        On Ctrl-C (or SIGTERM, see ``handle_sigterm``) at any stage; the finished points are saved,
        no final table or manifest is half-written, and the same call resumes.

    Notes
    -----
    Each worker commits its finished points as a part (data files, then the index that describes
    them: config hash, run token, points, row counts, CRC-32; atomic renames) at the end of each
    batch and at least every ``COMMIT_SECONDS`` of work; one worker with automatic batches runs
    them in this process and commits a part every ``COMMIT_SECONDS`` (``_run_here``). A rerun with the same config and the same
    code checks the parts it finds (a stat each; the CRC when the table streams them), discards
    foreign, torn or incomplete ones with one line each, and runs only the points missing. The
    final tables are streamed from the parts in point order and are the same as those of an
    uninterrupted run; they and the manifest are put in place together (the manifest last), and
    the parts are removed once they are.
    """
    if backend not in BACKENDS:
        raise SweepError(f"unknown backend {backend!r}; expected one of: {', '.join(BACKENDS)}")
    if backend == "dask":
        _distributed()  # fail before anything is written
    workers = workers or config.run.workers or 1
    if workers < 1:
        raise SweepError(f"workers must be >= 1, got {workers}")
    say = say or _say
    point_timeout = point_timeout if point_timeout is not None else getattr(config.run, "point_timeout", None)
    started = time.perf_counter()
    folder = Path(out_dir) / config.name
    digest = config_hash(config)
    if not wait:
        _probe_lock(folder)  # "busy" rather than what a running sweep's folder looks like
    current = dict(identity) if identity is not None else code_identity(with_files=True)  # once: git, file hashes
    _check_output(PartStore(folder), folder / MANIFEST_FILE, digest, force, current)  # before a dask cluster starts
    client = _dask_client(scheduler, workers) if backend == "dask" else None
    lock = FolderLock(folder)
    try:
        try:
            lock.acquire(wait=wait)
        except FolderLocked as exc:
            raise FolderBusyError(str(exc)) from None
        with lock:
            return _run_locked(config, folder, digest, lock.token, workers, backend, client, progress, force,
                               batch_size, point_timeout, say, started, reuse, current)
    finally:
        if client is not None:
            cluster = client.cluster if not scheduler else None
            client.close()
            if cluster is not None:
                cluster.close()


def _discard(store: PartStore, found: Sequence[tuple[Path, str]], say: Callable[[str], None]) -> None:
    for path, reason in found:
        points = ""
        try:
            listed = read_json(path)["points"]
            points = f"; its points {min(listed)}-{max(listed)} will be computed again"
        except (OSError, ValueError, KeyError, TypeError):
            pass
        say(f"{path}: {reason}: discarded{points}")
        store.discard(path)


def _run_locked(config: ExperimentConfig, folder: Path, digest: str, token: str, workers: int, backend: str,
                client: Any, progress: bool, force: bool, batch_size: int | None, point_timeout: float | None,
                say: Callable[[str], None], started: float, reuse: bool, current: dict[str, Any]) -> SweepResult:
    """``run_sweep`` once the folder's lock is held."""
    spec = config.spec
    points = expand(config)
    store = PartStore(folder, digest, token)
    manifest_path = folder / MANIFEST_FILE
    table_names = spec.table_names()
    table_path = folder / f"{table_names[0]}.parquet"
    starting = None  # the workers, while they start (``_start_workers``)
    readying: list = []  # on dask, the futures of the workers' readying tasks, held until the end
    stream = None  # the final tables, written as the parts come (``TableStream``)
    try:
        _check_output(store, manifest_path, digest, force, current)  # again: it may have changed while we waited
        stale = why_not_current(config, folder, current, library_versions()) if reuse and not force else None
        if reuse and not force and stale is None:
            manifest = read_json(manifest_path)
            return SweepResult(
                name=config.name, study=config.study, out_dir=folder, table_path=table_path,
                manifest_path=manifest_path, points=manifest["points"], computed=0, resumed=0,
                status_counts=manifest["status_counts"], wall_time=time.perf_counter() - started,
                workers=manifest.get("workers", 0), config_hash=digest, manifest=manifest, reused=True,
            )
        try:
            saved = store.read_identity()
        except ValueError as exc:
            say(f"{store.identity_path}: unreadable ({exc}); the saved points are discarded and computed again")
            store.clear()
            saved = None
        if saved is not None and saved.get("config_hash") != digest:  # --force: another config's parts
            store.clear()
            saved = None
        # with --force, the parts of this config are resumed even when other code computed them
        mixed = code_changes(saved, current) if saved is not None else []
        store.prepare()
        if saved is None:
            store.write_identity({"config_hash": digest, "config": resolved_config(config), **current})

        coords = coordinate_columns(config)
        scan = store.scan()
        _discard(store, scan.discarded, say)
        store.remove_orphans(scan.parts)
        accepted = {part.index_path for part in scan.parts}  # the parts found now, and this run's own
        resumed = len(scan.index())
        computed = 0
        warmed = resumed >= len(points)  # nothing left to compute: no kernels, no workers
        if not warmed:
            # The workers start first, and load their study while this process does its own part,
            # unless a cold cache must compile: then it does so here, saying so, before any worker starts.
            early = spec.loads_without_compiling(config.options)  # the cache holds its kernels compiled
            if early:
                starting = _start_workers(spec, config.options, workers, backend, client, os.getpid())
            with cold_start_messages(progress):
                _warm_up(spec, config.options, workers)
            warmed = True
            if not early:
                starting = _start_workers(spec, config.options, workers, backend, client, os.getpid())
            if isinstance(starting, list):  # dask's readying tasks: held until the batches are done
                readying, starting = starting, None
        # git and the source hashes once a sweep, not again at its end; the solver settings from a worker
        info = provenance(config, current, _first_ready(starting))
        prefetch_pandas_metadata([spec.declaration(name).arrow_schema(coords) for name in table_names
                                  if spec.declaration(name) is not None])
        stream = TableStream(store, [(name, spec.declaration(name)) for name in table_names], coords, info,
                             accepted, {token})
        stream.advance()  # the saved parts up to the first missing point, while the workers start
        task = {"owner": (digest, token), "parent": os.getpid(), "timeout": point_timeout}
        bar = tqdm(total=len(points), initial=resumed, desc=config.name, unit="pt", file=sys.stderr,
                   disable=not (progress and sys.stderr.isatty()), dynamic_ncols=True)
        size = None
        with bar:
            for _ in range(REPAIR_ROUNDS):
                finished = scan.index()
                missing = [point for point in points if point.index not in finished]
                computed += len(missing)
                cap = 8 * BATCH_CHUNK if spec.batched(config.options) else 256
                chosen = batch_size or config.run.batch_size  # a size asked for is every batch's size
                size = size or chosen or _auto_batch_size(len(missing), workers, cap)
                sizes = chosen or guided_size(workers, cap, smallest_batch(spec, config.options, cap))
                if missing:
                    if not warmed:  # a round of repair after a resume that had nothing left
                        with cold_start_messages(progress):
                            _warm_up(spec, config.options, workers)
                        warmed = True
                    _workers_ready(starting)
                    starting = None
                    results = _results(_batches(missing, sizes), spec, config.options, folder, coords, workers,
                                       backend, client, task, part_per_batch=bool(chosen))
                    with closing(results):  # on Ctrl-C, stop the workers (and a local dask cluster) now
                        for summaries in results:
                            bar.update(len(summaries))
                            stream.advance()
                scan = store.scan(accept=accepted, tokens={token})
                _discard(store, scan.discarded, say)  # written by an orphan of an ended sweep
                streamed = stream.finish(scan.parts, len(points))
                try:
                    staged_tables, rows = _stage_tables(store, scan, folder, spec, coords, info, config.options,
                                                        streamed)
                    break
                except CorruptPart as exc:
                    say(f"{exc.part.index_path}: {exc.reason}: discarded; its points "
                        f"{exc.part.first}-{exc.part.last} will be computed again")
                    store.discard(exc.part.index_path)
                    if exc.part.index_path in accepted:
                        resumed -= len(set(exc.part.points))
                        accepted.discard(exc.part.index_path)
                    scan = store.scan(accept=accepted, tokens={token})
                    bar.update(-len(exc.part.points))
            else:
                raise EnvironmentFault(f"{store.parts_dir}: parts keep failing their checksums after "
                                       f"{REPAIR_ROUNDS} rounds of repair (a failing disk?); delete the folder "
                                       "and rerun")
        finished = scan.index()
    except KeyboardInterrupt as exc:
        _workers_ready(starting, abort=True)
        _release(client, readying)
        if stream is not None:
            stream.abandon()
        done = len(store.scan(accept=None).index()) if store.parts_dir.exists() else 0
        raise SweepInterrupted(folder, min(done, len(points)), len(points), signal_number(exc)) from None
    except BaseException:
        _release(client, readying)
        if stream is not None:
            stream.abandon()
        raise
    _release(client, readying)

    counts = Counter(record["status"] for record in finished.values())
    status_counts = {status: counts[status] for status in sorted(counts, key=lambda s: (s != "ok", s))}
    wall_time = time.perf_counter() - started
    written = {name: f"{name}.parquet" for name in staged_tables}
    manifest = {
        "name": config.name,
        "study": config.study,
        "tables": written,
        "rows": rows,
        "points": len(points),
        "failed": {status: count for status, count in status_counts.items() if status != "ok"},
        "status_counts": status_counts,
        "errors": [{"point": index, "coords": points[index].coords, "error": finished[index]["error"],
                    "traceback": finished[index]["traceback"]}
                   for index in sorted(finished) if "traceback" in finished[index]],
        "computed": computed,
        "resumed": resumed,
        "wall_time_s": round(wall_time, 3),
        "workers": workers,
        "batch_size": size,
        "backend": backend,
        "point_timeout_s": point_timeout,
        "created": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        **info,
        # what a later run compares to reuse these results (sweep.reuse)
        RESULT_SOURCES_KEY: result_sources(current["source_files"]),
    }
    if mixed:
        manifest["resumed_across_code_changes"] = mixed
    try:
        _publish(folder, staged_tables, manifest, store)
    except KeyboardInterrupt as exc:  # held back until the tables and the manifest were in place
        raise SweepInterrupted(folder, len(points), len(points), signal_number(exc), complete=True) from None
    return SweepResult(
        name=config.name, study=config.study, out_dir=folder, table_path=table_path,
        manifest_path=manifest_path, points=len(points), computed=computed, resumed=resumed,
        status_counts=status_counts, wall_time=wall_time, workers=workers, config_hash=digest,
        manifest=manifest, rerun_reason="" if stale in (None, "no earlier result") else stale,
    )


def _stage_tables(store: PartStore, scan, folder: Path, spec: StudySpec, coords: Sequence[Column],
                  info: Mapping[str, Any], options: Any = None,
                  streamed: Mapping[str, tuple[str, int]] | None = None) -> tuple[dict[str, str], dict[str, int]]:
    """Every final table written under a temporary name beside its place: ({table: temporary
    file}, {table: rows}). ``streamed``: the declared tables a ``TableStream`` wrote already
    (``{table: (temporary file, rows)}``). On any exception (a corrupt part, Ctrl-C) the temporary
    files are removed."""
    table_names = spec.table_names()
    finished = scan.index()
    staged_tables: dict[str, str] = {}
    rows: dict[str, int] = {}
    streamed = dict(streamed or {})
    try:
        for name in table_names:
            declared = spec.declaration(name)
            target = folder / f"{name}.parquet"
            if declared is not None and name in streamed:
                staged_tables[name], rows[name] = streamed.pop(name)
                continue
            if declared is not None:
                if name == table_names[0] or store.table_parts(name, scan.parts):
                    staged_tables[name], rows[name] = store.stream_table(target, name, declared, coords, info,
                                                                         scan.parts, replace=False)
                continue
            found = [row for point in sorted(finished) for row in finished[point].get("tables", {}).get(name, [])]
            if found or name == table_names[0]:
                with staged(target, replace=False) as tmp:
                    write_rows(Path(tmp), found, None, coords, info)
                staged_tables[name], rows[name] = tmp, len(found)
        if spec.summarize is not None:  # tables over the whole sweep, from the ones just staged
            module, function = spec.summarize.split(":")
            made = getattr(importlib.import_module(module), function)(
                {name: Path(tmp) for name, tmp in staged_tables.items()}, options)
            for name, frame in made.items():
                with staged(folder / f"{name}.parquet", replace=False) as tmp:
                    write_table(Path(tmp), frame, info)
                staged_tables[name], rows[name] = tmp, len(frame)
    except BaseException:
        for tmp in [*staged_tables.values(), *(tmp for tmp, _ in streamed.values())]:
            Path(tmp).unlink(missing_ok=True)
        raise
    return staged_tables, rows


def _publish(folder: Path, staged_tables: Mapping[str, str], manifest: Mapping[str, Any], store: PartStore) -> None:
    """Put the staged tables and the manifest in place together: the manifest written aside, then,
    with SIGINT and SIGTERM held back, the old manifest removed, the tables renamed, the manifest
    renamed last (a reader that finds a manifest finds its tables), and the parts removed."""
    manifest_path = folder / MANIFEST_FILE
    try:
        with staged(manifest_path, replace=False) as manifest_tmp, open(manifest_tmp, "w", encoding="utf-8") as handle:
            handle.write(json.dumps(manifest, indent=2, sort_keys=False) + "\n")
            handle.flush()
            os.fsync(handle.fileno())
    except BaseException:
        for tmp in staged_tables.values():
            Path(tmp).unlink(missing_ok=True)
        raise
    with deferred_signals():
        manifest_path.unlink(missing_ok=True)
        for name, tmp in staged_tables.items():
            os.replace(tmp, folder / f"{name}.parquet")
        os.replace(manifest_tmp, manifest_path)
        store.clear()
