"""Building and caching the compiled kernels (``sim.compile``): one outcome table shared with
Python, and concurrent cold processes that compile once."""

from __future__ import annotations

import ast
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from arcstudy.model.params import GaitParams, RobotParams
from arcstudy.sim.compile import KERNELS_SOURCE, load_kernels
from arcstudy.sim.hybrid import cycle_start_state, simulator_class
from arcstudy.sim.outcomes import CODES, OUTCOMES
from arcstudy.studies.common import prepare

from conftest import REPO_ROOT


def test_the_kernel_and_python_share_one_outcome_table():
    """The compiled module's OUTCOME_* constants are written from ``sim.outcomes.OUTCOMES``; the
    kernel source defines none of its own, and maps each event to a name of the table."""
    kern, _ = load_kernels()
    constants = {name: getattr(kern, name) for name in dir(kern) if name.startswith("OUTCOME_")}
    assert constants == {f"OUTCOME_{name.upper()}": code for name, code in CODES.items()}
    assert [OUTCOMES[code] for code in kern.EVENT_OUTCOMES] == [
        "rocked_back", "lift_off", "slip", "touchdown", "no_touchdown", "no_touchdown"]
    assigned = {target.id for node in ast.walk(ast.parse(KERNELS_SOURCE.read_text()))
                if isinstance(node, ast.Assign) for target in node.targets if isinstance(target, ast.Name)}
    assert not {name for name in assigned if name.startswith("OUTCOME_") or name == "TH3_LIMIT"}


#: A cold process that compiles one small entry point (``momentum_xi``: ~1/7 of ``run_steps``'s
#: compilation, whose callees are most of the module) and evaluates it at the state given as JSON.
CHILD = """
import json, sys
import numpy as np
from arcstudy.sim.compile import load_kernels
kern, info = load_kernels(("momentum_xi",))
x, p = (np.array(v, dtype=float) for v in json.loads(sys.argv[1]))
print(json.dumps([kern.momentum_xi(x, p, np.empty(5)), info["compiled"]]))
"""


@pytest.mark.slow
def test_two_cold_processes_compile_once(tmp_path):
    """Both started at once on an empty cache directory: exactly one of them compiled the kernel
    (the other waited for the cache's lock and loaded it), and both give this process's number
    (same code, same machine: bitwise), the xi = sigma^2 / 2 of the Python model at that state."""
    g = prepare(RobotParams(radius=0.5), GaitParams(), calibrate_xi=16.27)
    q0, dq0 = cycle_start_state(g.biped, g.path, 1.1 * g.map.xi_c)
    x, p = np.concatenate([q0, dq0]), g.robot.vector()
    here = load_kernels(("momentum_xi",))[0].momentum_xi(x, p, np.empty(5))
    assert here == pytest.approx(0.5 * float(g.biped.momentum_row(q0) @ dq0) ** 2, rel=1e-12)  # the Python model's
    env = {**os.environ, "ARCSTUDY_CACHE_DIR": str(tmp_path / "cache"),
           "PYTHONPATH": os.pathsep.join(filter(None, [str(REPO_ROOT), os.environ.get("PYTHONPATH")]))}
    state = json.dumps([x.tolist(), p.tolist()])
    children = [subprocess.Popen([sys.executable, "-c", CHILD, state], env=env, stdout=subprocess.PIPE,
                                 stderr=subprocess.PIPE, text=True) for _ in range(2)]
    outputs = [child.communicate(timeout=600) for child in children]
    for child, (_out, err) in zip(children, outputs):
        assert child.returncode == 0, err
    results = [json.loads(out) for out, _ in outputs]
    assert [value for value, _ in results] == [here, here]
    assert sorted(compiled for _, compiled in results) == [[], ["momentum_xi"]]
    logs = list((tmp_path / "cache").glob("fast_*.compiled"))
    assert len(logs) == 1
    assert len(logs[0].read_text().splitlines()) == 1  # one line per compilation


def test_the_cache_lock_is_reentrant_in_its_process_and_exclusive_across_processes(tmp_path):
    """A nested lock on the same file in one process re-enters (flock would wait on itself); another
    process still cannot take it while it is held."""
    import fcntl
    import subprocess
    import sys

    from arcstudy.sim import compile as compile_module

    lock = tmp_path / "fast_x.lock"
    probe = ("import fcntl, sys\nfh = open(sys.argv[1], 'a')\n"
             "try:\n    fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)\nexcept BlockingIOError:\n"
             "    sys.exit(7)\n")
    with compile_module._locked(lock):
        with compile_module._locked(lock):  # returns at once instead of blocking forever
            held = subprocess.run([sys.executable, "-c", probe, str(lock)], timeout=60)
        still = subprocess.run([sys.executable, "-c", probe, str(lock)], timeout=60)
    assert held.returncode == 7 and still.returncode == 7  # the outer lock is held throughout
    free = subprocess.run([sys.executable, "-c", probe, str(lock)], timeout=60)
    assert free.returncode == 0
    with open(lock, "a") as fh:  # and released: this process can take it again
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        fcntl.flock(fh.fileno(), fcntl.LOCK_UN)


def test_compiled_kernels_load_without_the_cache_lock(monkeypatch):
    """Kernels the cache holds compiled load without taking the cache's lock (which orders only
    the writers), so the workers of a sweep load them at once; the loaded kernel is the cached
    one (the same results as the process's own)."""
    from arcstudy.sim import compile as compile_module

    compile_module.load_kernels()  # compiled (the session's warm-up), and loaded here
    loaded = compile_module._LOADED

    def no_lock(path):
        raise AssertionError(f"took the lock {path}")

    monkeypatch.setattr(compile_module, "_LOADED", {})  # as in a fresh worker
    monkeypatch.setattr(compile_module, "_locked", no_lock)
    module, info = compile_module.load_kernels()
    assert info["compiled"] == [] and "run_steps" in info["ready"]
    assert info["key"] in loaded and module is not loaded[info["key"]][0]  # loaded again, from the cache
    g = prepare(RobotParams(radius=0.5), GaitParams(), calibrate_xi=16.27)
    x0 = cycle_start_state(g.biped, g.path, 1.1 * g.map.xi_c)
    fresh = simulator_class("fast")(g.biped, g.path, sample_rate=0.0).run(*x0, 2, record=False)
    monkeypatch.setattr(compile_module, "_LOADED", loaded)
    before = simulator_class("fast")(g.biped, g.path, sample_rate=0.0).run(*x0, 2, record=False)
    assert [s.xi_pre for s in fresh.steps] == [s.xi_pre for s in before.steps]
