"""Shared test setup: ``tests/`` is importable (for ``_fake_study``), here and in subprocesses;
the derived model and the compiled kernels are cached in a temporary directory, never in the
user's ``~/.cache/arcstudy``, and made ready once before the first test (``warm_kernels``), so that
``--durations`` charges each test its own time, not the compilation of whichever came first.

Tests of many seconds (about 10 s or more on a loaded 2-core host, measured with ``--durations``)
are marked ``slow``; ``make test-fast`` (``pytest -m "not slow"``) leaves them out.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

import pytest

TESTS_DIR = Path(__file__).resolve().parent
REPO_ROOT = TESTS_DIR.parent

# Set at import, before anything reads it, and inherited by every subprocess the tests start. An
# explicit ARCSTUDY_CACHE_DIR is kept; otherwise one directory per user under the system's temp
# directory, kept between sessions so that only the first session compiles (~20 s).
os.environ.setdefault("ARCSTUDY_CACHE_DIR", str(Path(tempfile.gettempdir()) / f"arcstudy-tests-{os.getuid()}"))

if str(TESTS_DIR) not in sys.path:
    sys.path.insert(0, str(TESTS_DIR))


_WARM_UP = {}


@pytest.fixture(scope="session", autouse=True)
def warm_kernels():
    """Derive the models and compile (or load from the cache) every numba kernel once, before the
    first test: the biped's and the passive walker's (seconds, in the summary)."""
    from arcstudy.analysis.passive import warm_up as warm_passive
    from arcstudy.model.codegen import load_generated
    from arcstudy.sim.compile import warm_up as warm_fast

    start = time.perf_counter()
    load_generated()
    _WARM_UP["model_s"] = time.perf_counter() - start
    _WARM_UP["fast_kernels_s"] = warm_fast()
    _WARM_UP["passive_kernels_s"] = warm_passive()


def pytest_terminal_summary(terminalreporter):
    if _WARM_UP:
        parts = ", ".join(f"{name[:-2].replace('_', ' ')} {seconds:.1f} s" for name, seconds in _WARM_UP.items())
        terminalreporter.write_line(f"warm-up before the first test (in its setup time): {parts}")


def write_sweep_table(frame, path, config_hash: str) -> None:
    """A parquet table as a sweep writes it for the report: the rows, and the provenance record in
    the file's metadata naming the config hash the manifest records."""
    import json

    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pandas(frame, preserve_index=False)
    metadata = {**(table.schema.metadata or {}), b"arcstudy": json.dumps({"config_hash": config_hash}).encode()}
    pq.write_table(table.replace_schema_metadata(metadata), path)


def subprocess_env(**extra: str) -> dict[str, str]:
    """The environment for a ``python -m arcstudy.cli`` child that sees the fake studies."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO_ROOT), str(TESTS_DIR), env.get("PYTHONPATH")]))
    env["ARCSTUDY_EXTRA_STUDIES"] = "_fake_study:FAKE_STUDIES"
    env.update(extra)
    return env


@pytest.fixture
def fake_studies(monkeypatch):
    """Register the stand-in studies of ``_fake_study`` in the registry for one test."""
    import _fake_study

    from arcstudy.sweep import registry

    for name, spec in _fake_study.FAKE_STUDIES.items():
        monkeypatch.setitem(registry.STUDIES, name, spec)
    # Worker processes import the study function by reference: they need tests/ on their path too.
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(filter(None, [str(TESTS_DIR), os.environ.get("PYTHONPATH")])))
    monkeypatch.delenv("ARCSTUDY_FAKE_SLEEP", raising=False)
    monkeypatch.delenv("ARCSTUDY_FAKE_LOG", raising=False)
    monkeypatch.delenv("ARCSTUDY_FAKE_INTERRUPT", raising=False)
    monkeypatch.delenv("ARCSTUDY_FAKE_INTERRUPT_IN_KERNEL", raising=False)
    return _fake_study


@pytest.fixture(scope="session")
def gaits():
    """``gaits(radius)``: the paper's robot at that foot radius, torso calibrated to xi_c = 16.27
    (Table 2), prepared once per session."""
    from arcstudy.model.params import GaitParams, RobotParams
    from arcstudy.studies.common import prepare

    cache = {}

    def get(radius):
        if radius not in cache:
            cache[radius] = prepare(RobotParams(radius=radius), GaitParams(), calibrate_xi=16.27)
        return cache[radius]
    return get
