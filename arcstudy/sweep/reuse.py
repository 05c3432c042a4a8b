"""Whether a finished result folder can stand for a new run of its config (``make report`` reruns
only what changed).

A sweep's tables are a pure function of its resolved config (robot included: a robot file's and
``--set``'s values are in it), the code that can compute them and the numerical libraries. So a
folder is *current* when its manifest has the config's hash, the same sources of the layers a
sweep can import, the same model derivation and the same library versions, and it is *complete*
when nothing of a rerun is pending and every table its manifest names is there, readable and of
this config. ``why_not_current`` says why not in a few words (``None``: reuse it).

The sources that count are the package's minus the layers above the sweep (``report/``, the CLI
and the benchmarks; ``tests/test_layers.py`` keeps a sweep from importing them), so that editing a
figure reruns no sweep. A study whose code lives outside the package (a plugin from
``ARCSTUDY_EXTRA_STUDIES``) is never reused: nothing identifies its code.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from .config import ExperimentConfig, config_hash
from .registry import LazyStudy
from .store import MANIFEST_FILE, METADATA_KEY, PartStore, read_json

#: Package files a sweep never imports (the layers above it): they change no result.
NOT_RESULT_SOURCES = ("report/", "cli.py", "bench.py", "bench_scale.py")
#: The manifest key holding the digests of the sources that computed the tables.
RESULT_SOURCES_KEY = "result_source_files"


def result_sources(source_files: Mapping[str, str]) -> dict[str, str]:
    """The per-file digests (``code_identity(with_files=True)["source_files"]``) of the sources
    that can change a sweep's tables."""
    return {name: digest for name, digest in sorted(source_files.items()) if not name.startswith(NOT_RESULT_SOURCES)}


def _study_is_identified(config: ExperimentConfig) -> bool:
    """Whether the study's code is part of the package (whose sources identify it)."""
    run = config.spec.run
    return isinstance(run, LazyStudy) or str(getattr(run, "__module__", "")).startswith("arcstudy.")


def _changed_files(before: Mapping[str, str], after: Mapping[str, str]) -> str:
    files = sorted([f"{name} edited" for name in before.keys() & after.keys() if before[name] != after[name]]
                   + [f"{name} added" for name in after.keys() - before.keys()]
                   + [f"{name} removed" for name in before.keys() - after.keys()])
    return ", ".join(files[:4]) + (f" and {len(files) - 4} more" if len(files) > 4 else "")


def _table_problem(path: Path, digest: str, min_rows: int = 0) -> str | None:
    import pyarrow.parquet as pq  # the runner has it loaded already

    if not path.is_file():
        return f"{path.name} is missing"
    try:
        footer = pq.read_metadata(path)
        stored = json.loads((footer.schema.to_arrow_schema().metadata or {}).get(METADATA_KEY, b"{}"))
    except (OSError, ValueError) as exc:
        return f"{path.name} is unreadable ({exc})"
    if stored.get("config_hash") != digest:
        return f"{path.name} is another config's"
    if footer.num_rows < min_rows:
        return f"{path.name} has {footer.num_rows} rows for {min_rows} points"
    return None


def why_not_current(config: ExperimentConfig, folder: str | Path, identity: Mapping[str, Any],
                    versions: Mapping[str, str]) -> str | None:
    """Why the results in ``folder`` cannot stand for a run of ``config`` now; None if they can.

    Parameters
    ----------
    config : ExperimentConfig
    folder : str or Path
        The sweep's folder ``OUT/<name>/``.
    identity : mapping
        ``code_identity(with_files=True)`` of the code that would run now.
    versions : mapping
        ``library_versions()`` now.

    Returns
    -------
    str or None
        ``"no earlier result"``, ``"the config or robot changed"``, ``"code changed: ..."``,
        ``"numpy 2.3.0 -> 2.4.6"``, ``"unfinished"``, ``"stability.parquet is missing"``... or None.
    """
    folder = Path(folder)
    manifest_path = folder / MANIFEST_FILE
    if not manifest_path.is_file():
        return "no earlier result"
    try:
        manifest = read_json(manifest_path)
    except (OSError, ValueError):
        return f"{MANIFEST_FILE} is unreadable"
    if not isinstance(manifest, dict):
        return f"{MANIFEST_FILE} is unreadable"
    digest = config_hash(config)
    if manifest.get("config_hash") != digest:
        return "the config or robot changed"
    if not _study_is_identified(config):
        return f"the code of study {config.study!r} is outside arcstudy (nothing identifies it)"
    if PartStore(folder).parts_dir.exists():
        return "a rerun of it is unfinished"
    before, now = manifest.get(RESULT_SOURCES_KEY), result_sources(identity.get("source_files") or {})
    if not isinstance(before, dict):
        return "made by an arcstudy that did not record its sources"
    if before != now:
        return f"code changed: {_changed_files(before, now)}"
    if manifest.get("derivation_hash") != identity.get("derivation_hash"):
        return "the model derivation changed"
    old_versions = manifest.get("versions") or {}
    moved = [f"{name} {old_versions.get(name)} -> {version}" for name, version in versions.items()
             if old_versions.get(name) != version]
    if moved:
        return ", ".join(moved)
    if (manifest.get("status_counts") or {}).get("error"):
        return "some points raised (a bug) last time"
    tables = manifest.get("tables")
    names = config.spec.table_names()
    if not isinstance(tables, dict) or names[0] not in tables or not set(tables) <= set(names):
        return f"{MANIFEST_FILE} lists other tables than study {config.study!r} writes"
    for name, file in tables.items():
        # every point has a row in the main table
        problem = _table_problem(folder / str(file), digest, config.num_points if name == names[0] else 0)
        if problem:
            return problem
    return None
