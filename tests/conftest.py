"""Shared test setup: ``tests/`` is importable (for ``_fake_study``), here and in subprocesses;
the derived model and the compiled kernels are cached in a temporary directory, never in the
user's ``~/.cache/arcstudy``, and made ready once before the first test (``warm_kernels``), so that
``--durations`` charges each test its own time, not the compilation of whichever came first.

Tests of many seconds (about 10 s or more on a loaded 2-core host, measured with ``--durations``)
are marked ``slow``; ``make test-fast`` (``pytest -m "not slow"``) leaves them out. ``make test``
runs the files on every core (pytest-xdist, ``--dist loadfile``, D340); each worker warms up once,
and the summary gives each worker's warm-up.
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
#: Per xdist worker, the warm-up seconds it sent back (``pytest_testnodedown``), for the summary.
_WORKER_WARM_UPS = {}


def _warm_up_steps():
    """(name, callable) of the warm-up, in the order this process runs them. Without xdist, or on
    its first worker: the biped's generated model, its kernels (the long compilation, under the
    cache's file lock), then the passive walker's. A second worker starts with the passive walker
    (its kernels compiled meanwhile on the other core) and then loads the biped's kernels, waiting
    on the lock while the first worker compiles them: a cold cache compiles each kernel once, not
    once per worker."""
    from arcstudy.analysis.passive import warm_up as warm_passive
    from arcstudy.model.codegen import load_generated
    from arcstudy.sim.compile import warm_up as warm_fast

    steps = [("model_s", load_generated), ("fast_kernels_s", warm_fast), ("passive_kernels_s", warm_passive)]
    worker = os.environ.get("PYTEST_XDIST_WORKER", "gw0")  # "gw0", "gw1", ... under pytest -n
    index = int(worker[2:]) if worker[2:].isdigit() else 0
    shift = -(index % len(steps))
    return steps[shift:] + steps[:shift] if shift else steps


@pytest.fixture(scope="session", autouse=True)
def warm_kernels():
    """Load the models and compile (or load from the cache) every numba kernel once, before the
    first test: the biped's and the passive walker's (seconds, in the summary)."""
    for name, step in _warm_up_steps():
        start = time.perf_counter()
        step()
        _WARM_UP[name] = time.perf_counter() - start


def _summary(seconds: dict) -> str:
    return ", ".join(f"{name[:-2].replace('_', ' ')} {value:.1f} s" for name, value in seconds.items())


def pytest_sessionfinish(session):
    workeroutput = getattr(session.config, "workeroutput", None)  # set on an xdist worker only
    if workeroutput is not None and _WARM_UP:
        workeroutput["arcstudy_warm_up"] = dict(_WARM_UP)


@pytest.hookimpl(optionalhook=True)
def pytest_testnodedown(node, error):
    """xdist, in the controller: a worker finished; keep the warm-up seconds it sent."""
    seconds = getattr(node, "workeroutput", {}).get("arcstudy_warm_up")
    if seconds:
        _WORKER_WARM_UPS[node.gateway.id] = seconds


#: How many fast tests a ``slow`` one stands for when the workers' queue is ordered (slow tests take
#: ~2-30 s, the others ~0.01-1 s; measured with ``--durations``).
SLOW_WEIGHT = 30


def pytest_configure(config):
    if getattr(config.option, "numprocesses", None):
        # xdist's queue in the order pytest_collection_modifyitems gives (not by test count)
        config.option.loadscopereorder = False


@pytest.hookimpl(trylast=True)  # after -m has deselected: weigh only the tests that run
def pytest_collection_modifyitems(config, items):
    """Under xdist: the files with the most work first (slow tests weigh ``SLOW_WEIGHT``, others 1),
    each file's tests in their order. A worker takes the next file as it finishes one, so the long
    files start early and the short ones fill in at the end, instead of a long file starting last."""
    if not getattr(config.option, "numprocesses", None):
        return
    weight = {}
    for item in items:
        weight[item.path] = weight.get(item.path, 0) + (SLOW_WEIGHT if item.get_closest_marker("slow") else 1)
    items.sort(key=lambda item: -weight[item.path])  # stable: a file's tests keep their order


def pytest_terminal_summary(terminalreporter):
    if _WARM_UP:
        terminalreporter.write_line(f"warm-up before the first test (in its setup time): {_summary(_WARM_UP)}")
    for worker, seconds in sorted(_WORKER_WARM_UPS.items()):
        terminalreporter.write_line(f"warm-up of {worker} (in its first test's setup time, with any wait for "
                                    f"another worker's compilation): {_summary(seconds)}")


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
