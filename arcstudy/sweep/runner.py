"""Run a sweep: points in parallel, each batch committed as it finishes, resumable, reproducible.

The table a sweep writes depends only on its config: rows are sorted by point index, and each
point's row is a pure function of its parameters, whatever the number of workers, the batching or
the interruptions on the way.

Example
-------
>>> from arcstudy.sweep import load_config, run_sweep
>>> result = run_sweep(load_config("configs/paper/fig09-stability.yaml"), "out/paper", workers=2)  # doctest: +SKIP
>>> result.table_path, result.status_counts                                                       # doctest: +SKIP
(PosixPath('out/paper/fig09-stability/stability.parquet'), {'ok': 71})
"""

from __future__ import annotations

import hashlib
import importlib
import json
import math
import platform
import subprocess
import sys
import time
import traceback
import uuid
from collections import Counter
from collections.abc import Iterator, Mapping, Sequence
from contextlib import closing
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
from arcstudy.sweep.store import MANIFEST_FILE, Columns, PartStore, read_json, scalar, write_json, write_rows

if TYPE_CHECKING:  # pandas is imported where a frame is made: a worker never needs it (~0.2 s of its start)
    import pandas as pd

#: The status of a point whose study raised (a bug), as opposed to a named physical outcome.
ERROR_STATUS = "error"

BACKENDS = ("loky", "dask")
#: Libraries whose versions go into the provenance.
VERSIONED = ("numpy", "scipy", "sympy", "numba", "llvmlite", "pandas", "pyarrow", "joblib", "pydantic")


class SweepError(Exception):
    """A sweep that cannot start (output folder conflict, missing backend…)."""


class OutputConflictError(SweepError):
    """The output folder holds results or parts of a different config."""


class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C during a sweep; the finished points are saved and a rerun resumes.

    Attributes
    ----------
    out_dir : Path
    done, total : int
        Points saved so far, and in the sweep.
    """

    def __init__(self, out_dir: Path, done: int, total: int):
        super().__init__(f"{out_dir}: interrupted with {done} of {total} points saved")
        self.out_dir, self.done, self.total = out_dir, done, total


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
    """Versions of Python and of the numerical libraries (without importing them)."""
    versions = {"python": platform.python_version()}
    for name in VERSIONED:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = "not installed"
    return versions


def provenance(config: ExperimentConfig, identity: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """What made a table: resolved config and its hash, code, library versions, solver settings.

    ``identity`` is the ``code_identity`` taken when the sweep started (the code its workers ran);
    taken now when None.
    """
    code = {key: value for key, value in (identity or code_identity()).items() if key != "source_files"}
    return {
        "config_hash": config_hash(config),
        "config": resolved_config(config),
        # The robot file and --set overrides a config was composed from (their values are in "config").
        **({"composed_from": config.origin} if config.origin else {}),
        **code,
        "versions": library_versions(),
        "solver": config.spec.solver_settings(),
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


def run_point_tables(spec: StudySpec, options: Any, point: Point) -> dict[str, Any]:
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
        out = conform_result(spec.run(point.robot, point.gait, options if point.options is None else point.options), spec, prefix)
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


def run_chunk(spec: StudySpec, options: Any, points: Sequence[Point]) -> list[dict[str, Any]]:
    """The records of a chunk of points: one ``run_batch`` call when the study batches with these
    options, else (or if the batch raises or breaks the declaration) point by point, so that a
    raising point is an error row of its own and the others are still results."""
    if len(points) > 1 and spec.batched(options) and all(point.options is None for point in points):
        try:
            return conform_batch(spec.run_batch([(point.robot, point.gait) for point in points], options),
                                 spec, points)
        except Exception as exc:  # noqa: BLE001 -- the point-by-point route says which point it was
            reraise_interrupt(exc)
    return [run_point_tables(spec, options, point) for point in points]


#: A worker commits its finished points at least this often [s], whatever the batch size, so that
#: an interruption loses at most this much work per worker.
COMMIT_SECONDS = 2.0


def _run_batch(spec: StudySpec, options: Any, points: Sequence[Point], folder: Path, coords: Sequence[Column],
               commit_seconds: float) -> list[dict[str, Any]]:
    """Run a batch in a worker, committing a part every ``commit_seconds`` of work and at its end.

    Returns the ``{"point", "status"}`` of each point (the rows are in the part files).
    """
    store = PartStore(folder)
    tables = [(name, spec.declaration(name)) for name in spec.table_names()]
    done, pending = [], []
    started = time.monotonic()
    chunk = BATCH_CHUNK if spec.batched(options) else 1
    try:
        for first in range(0, len(points), chunk):
            pending += run_chunk(spec, options, points[first:first + chunk])
            if time.monotonic() - started >= commit_seconds:
                store.write_part(pending, tables, coords)
                done += pending
                pending, started = [], time.monotonic()
    finally:  # also on Ctrl-C in this process: what is finished is kept
        if pending:
            store.write_part(pending, tables, coords)
            done += pending
    return [{"point": record["point"], "status": record["status"]} for record in done]


#: Points per ``run_batch`` call of a batched study (~25 ms of vectorised work for the stability
#: map: long enough to amortise the call, short against ``COMMIT_SECONDS``).
BATCH_CHUNK = 512


def _batches(points: Sequence[Point], size: int) -> list[list[Point]]:
    return [list(points[i:i + size]) for i in range(0, len(points), size)]


def _auto_batch_size(missing: int, workers: int, cap: int = 256) -> int:
    # ~8 tasks per worker balances the load. At most 256 points per task: a stability point takes
    # ~0.5 ms, so smaller tasks spend their time on dispatch and on committing part files (16 per
    # task gave a 2-worker efficiency of 0.75-0.78); what an interruption loses stays small
    # (256 x 0.5 ms), and slow studies have few points, hence small tasks anyway. A batched study
    # (~0.05 ms a point) takes ``cap`` = 8 chunks per task, for the same reasons.
    return max(1, min(cap, math.ceil(missing / (workers * 8))))


class CodeChangedError(OutputConflictError):
    """The unfinished parts of this config were computed by other code (commit, sources, model)."""


def _check_output(store: PartStore, manifest_path: Path, digest: str, force: bool) -> None:
    identity = store.read_identity()
    if identity is not None and identity.get("config_hash") != digest:
        if not force:
            raise OutputConflictError(
                f"{store.out_dir}: holds unfinished parts of a different config "
                f"(hash {identity.get('config_hash', '?')[:12]}, this one {digest[:12]}); "
                "rerun with --force to discard them, or choose another --out or name"
            )
    elif identity is not None and not force:
        changes = code_changes(identity, code_identity(with_files=True))
        if changes:
            raise CodeChangedError(
                f"{store.out_dir}: its saved points were computed by other code ({'; '.join(changes)}); "
                "resuming would mix two versions in one table. Rerun with --force to resume anyway "
                f"(the manifest records both), or delete {store.parts_dir} to start afresh"
            )
    if manifest_path.exists() and not force:
        try:
            old = read_json(manifest_path).get("config_hash")
        except ValueError:
            old = None
        if old != digest:
            raise OutputConflictError(
                f"{store.out_dir}: holds results of a different config "
                f"(hash {str(old)[:12]}, this one {digest[:12]}); "
                "rerun with --force to overwrite them, or choose another --out or name"
            )


def check_output(config: ExperimentConfig, out_dir: str | Path, force: bool = False) -> Path:
    """The sweep's folder ``out_dir/<name>``; OutputConflictError if it holds another config's results."""
    folder = Path(out_dir) / config.name
    _check_output(PartStore(folder), folder / MANIFEST_FILE, config_hash(config), force)
    return folder


def _distributed():
    try:
        import distributed
    except ImportError:
        raise SweepError(
            "backend 'dask' needs the 'distributed' package: pip install 'arcstudy[dask]'"
        ) from None
    return distributed


def _results(batches: list[list[Point]], spec: StudySpec, options: Any, folder: Path, coords: Sequence[Column],
             workers: int, backend: str, scheduler: str | None) -> Iterator[list[dict[str, Any]]]:
    """``{"point", "status"}`` of each batch's points as the batch finishes (in no particular order);
    the workers commit the parts themselves."""
    if not batches:
        return
    if backend == "loky":
        tasks = (delayed(_run_batch)(spec, options, batch, folder, coords, COMMIT_SECONDS) for batch in batches)
        yield from Parallel(n_jobs=workers, backend="loky", return_as="generator_unordered")(tasks)
        return
    distributed = _distributed()
    client = distributed.Client(scheduler) if scheduler else distributed.Client(
        n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
    )
    futures = []
    try:
        # One future per batch, followed as each finishes: the progress bar moves per batch, and a
        # batch whose worker is lost is rerun by the scheduler on another worker (its future then
        # completes there; points it had committed before are written once, see store). The
        # arguments go with each task, not scattered: scattered data dies with its worker.
        futures = [client.submit(_run_batch, spec, options, batch, folder, coords, COMMIT_SECONDS,
                                 key=f"arcstudy-batch-{batch[0].index}-{uuid.uuid4().hex[:8]}")
                   for batch in batches]
        for future in distributed.as_completed(futures, loop=client.loop):  # not the default client's
            yield future.result()
    finally:
        if futures:
            client.cancel(futures)
        client.close()
        if not scheduler and client.cluster is not None:
            client.cluster.close()


def _warm_up(spec: StudySpec, options: Any) -> None:
    """Compile (or load) the numba kernels a study uses, once here rather than in every cold worker."""
    if getattr(options, "engine", None) == "fast":
        from arcstudy.sim.compile import warm_up  # numba: only for studies that use it

        warm_up()
    if spec.warm_up:
        module, _, function = spec.warm_up.partition(":")
        getattr(importlib.import_module(module), function)()


def run_sweep(config: ExperimentConfig, out_dir: str | Path, workers: int | None = None,
              backend: str = "loky", scheduler: str | None = None, progress: bool = True,
              force: bool = False, batch_size: int | None = None, reuse: bool = True) -> SweepResult:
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

    Returns
    -------
    SweepResult

    Raises
    ------
    OutputConflictError
        The folder holds parts or results of a different config and ``force`` is False.
    CodeChangedError
        Its unfinished parts were computed with another git commit, other package sources (a
        dirty tree counts) or another model derivation, and ``force`` is False.
    SweepInterrupted
        On Ctrl-C; the finished points are saved, and the same call resumes.

    Notes
    -----
    Each worker commits its finished points as a part (``.parts/part-A-B.<table>.parquet``, then the
    index ``part-A-B.json``; atomic renames) at the end of each batch and at least every
    ``COMMIT_SECONDS`` of work. A rerun with the same config and the same code reads them back and
    runs only the missing points. The final tables are streamed from the parts in point order and
    are the same as those of an uninterrupted run; the parts are removed once they are written.
    """
    if backend not in BACKENDS:
        raise SweepError(f"unknown backend {backend!r}; expected one of: {', '.join(BACKENDS)}")
    if backend == "dask":
        _distributed()  # fail before anything is written
    workers = workers or config.run.workers or 1
    if workers < 1:
        raise SweepError(f"workers must be >= 1, got {workers}")
    started = time.perf_counter()
    spec = config.spec
    points = expand(config)
    digest = config_hash(config)
    folder = Path(out_dir) / config.name
    store = PartStore(folder)
    manifest_path = folder / MANIFEST_FILE
    table_names = spec.table_names()
    table_path = folder / f"{table_names[0]}.parquet"

    _check_output(store, manifest_path, digest, force)
    current = code_identity(with_files=True)
    stale = why_not_current(config, folder, current, library_versions()) if reuse and not force else None
    if reuse and not force and stale is None:
        manifest = read_json(manifest_path)
        return SweepResult(
            name=config.name, study=config.study, out_dir=folder, table_path=table_path,
            manifest_path=manifest_path, points=manifest["points"], computed=0, resumed=0,
            status_counts=manifest["status_counts"], wall_time=time.perf_counter() - started,
            workers=manifest.get("workers", 0), config_hash=digest, manifest=manifest, reused=True,
        )
    saved = store.read_identity()
    if saved is not None and saved.get("config_hash") != digest:  # --force: another config's parts
        store.clear()
        saved = None
    # with --force, the parts of this config are resumed even when other code computed them
    mixed = code_changes(saved, current) if saved is not None else []
    if saved is None:
        store.write_identity({"config_hash": digest, "config": resolved_config(config), **current})

    coords = coordinate_columns(config)
    finished = store.load_index()
    missing = [point for point in points if point.index not in finished]
    resumed = len(points) - len(missing)
    cap = 8 * BATCH_CHUNK if spec.batched(config.options) else 256
    size = batch_size or config.run.batch_size or _auto_batch_size(len(missing), workers, cap)
    if missing:
        _warm_up(spec, config.options)
    bar = tqdm(total=len(points), initial=resumed, desc=config.name, unit="pt", file=sys.stderr,
               disable=not (progress and sys.stderr.isatty()), dynamic_ncols=True)
    try:
        with bar:
            results = _results(_batches(missing, size), spec, config.options, folder, coords, workers,
                               backend, scheduler)
            with closing(results):  # on Ctrl-C, stop the workers (and a local dask cluster) now
                for summaries in results:
                    bar.update(len(summaries))
    except KeyboardInterrupt:
        raise SweepInterrupted(folder, len(store.load_index()), len(points)) from None

    finished = store.load_index()
    info = provenance(config, current)  # git and the source hashes once a sweep, not again at its end
    written = {}
    for name in table_names:
        declared = spec.declaration(name)
        if declared is not None:
            if name == table_names[0] or store.table_parts(name):
                store.stream_table(folder / f"{name}.parquet", name, declared, coords, info)
                written[name] = f"{name}.parquet"
            continue
        rows = [row for point in sorted(finished) for row in finished[point].get("tables", {}).get(name, [])]
        if rows or name == table_names[0]:
            write_rows(folder / f"{name}.parquet", rows, None, coords, info)
            written[name] = f"{name}.parquet"
    counts = Counter(record["status"] for record in finished.values())
    status_counts = {status: counts[status] for status in sorted(counts, key=lambda s: (s != "ok", s))}
    wall_time = time.perf_counter() - started
    manifest = {
        "name": config.name,
        "study": config.study,
        "tables": written,
        "points": len(points),
        "failed": {status: count for status, count in status_counts.items() if status != "ok"},
        "status_counts": status_counts,
        "errors": [{"point": index, "coords": points[index].coords, "error": finished[index]["error"],
                    "traceback": finished[index]["traceback"]}
                   for index in sorted(finished) if "traceback" in finished[index]],
        "computed": len(missing),
        "resumed": resumed,
        "wall_time_s": round(wall_time, 3),
        "workers": workers,
        "batch_size": size,
        "backend": backend,
        "created": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        **info,
        # what a later run compares to reuse these results (sweep.reuse)
        RESULT_SOURCES_KEY: result_sources(current["source_files"]),
    }
    if mixed:
        manifest["resumed_across_code_changes"] = mixed
    write_json(manifest_path, manifest)
    store.clear()
    return SweepResult(
        name=config.name, study=config.study, out_dir=folder, table_path=table_path,
        manifest_path=manifest_path, points=len(points), computed=len(missing), resumed=resumed,
        status_counts=status_counts, wall_time=wall_time, workers=workers, config_hash=digest,
        manifest=manifest, rerun_reason="" if stale in (None, "no earlier result") else stale,
    )
