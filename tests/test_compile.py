"""Loading and caching the compiled kernels (``sim.compile``, ``sim.kernels``): one outcome table
shared with Python, a cache directory keyed by every source the machine code depends on, and
concurrent cold processes that compile once."""

from __future__ import annotations

import ast
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from arcstudy.model.params import GaitParams, RobotParams
from arcstudy.sim import compile as compile_module
from arcstudy.sim.compile import KERNELS_DIR, load_kernels
from arcstudy.sim.hybrid import cycle_start_state, simulator_class
from arcstudy.sim.outcomes import CODES, OUTCOMES
from arcstudy.studies.common import prepare

from conftest import REPO_ROOT


def test_the_kernel_and_python_share_one_outcome_table():
    """``sim.outcomes`` names every code of its table once (``OUTCOME_<NAME>``); the kernels import
    them, define none of their own, and map each event to a name of the table."""
    from arcstudy.sim import outcomes

    constants = {name: getattr(outcomes, name) for name in dir(outcomes) if name.startswith("OUTCOME_")}
    assert constants == {f"OUTCOME_{name.upper()}": code for name, code in CODES.items()}
    kern, _ = load_kernels()
    assert {name: getattr(kern, name) for name in dir(kern) if name.startswith("OUTCOME_")}.items() <= constants.items()
    assert kern.TH3_LIMIT == outcomes.TH3_LIMIT
    assert [OUTCOMES[code] for code in kern.EVENT_OUTCOMES] == [
        "rocked_back", "lift_off", "slip", "touchdown", "no_touchdown", "no_touchdown"]
    for path in KERNELS_DIR.glob("*.py"):
        assigned = {target.id for node in ast.walk(ast.parse(path.read_text()))
                    if isinstance(node, ast.Assign) for target in node.targets if isinstance(target, ast.Name)}
        assert not {name for name in assigned if name.startswith("OUTCOME_") or name == "TH3_LIMIT"}, path.name


def test_the_kernels_take_values_from_outside_the_engine_only_through_the_layout():
    """numba freezes a global's value into the machine code, and the cache key hashes the kernels'
    files and the values of ``kernels.layout``: so a kernel module imports from outside the
    package only numpy, numba, math, types, (``model``) the generated model and (``impact``) the
    impact rule whose functions it compiles (``model.impact_rule``, a file the key hashes), and
    everything else through ``layout``, which the key covers."""
    allowed = {"math", "numpy", "numba", "types"}
    for path in KERNELS_DIR.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                assert {alias.name.split(".")[0] for alias in node.names} <= allowed, path.name
            elif isinstance(node, ast.ImportFrom):
                outside = node.level > 1 or (node.level == 0 and node.module.split(".")[0] not in allowed)
                if not outside:
                    continue
                where = (path.stem, "." * node.level + (node.module or ""))
                assert where in {("layout", "...model.impact_rule"), ("layout", "...model.params"),
                                 ("layout", "..outcomes"), ("model", "...model.generated"), ("jit", "..compile"),
                                 ("impact", "...model")}, where
                if where == ("impact", "...model"):
                    assert [alias.name for alias in node.names] == ["impact_rule"]


def test_a_changed_kernel_source_or_constant_gives_another_cache_directory(tmp_path, monkeypatch):
    """numba's cache does not see a changed callee in another file: the engine's key does. A byte
    changed in any kernel module, or a value of the layout (here the code of a contact mode), gives
    another key, so numba never loads machine code built from other sources."""
    import shutil

    from arcstudy.sim.kernels import layout

    copy = tmp_path / "kernels"
    shutil.copytree(KERNELS_DIR, copy, ignore=shutil.ignore_patterns("__pycache__"))
    base = compile_module.sources_key(copy)
    assert base == compile_module.sources_key(KERNELS_DIR) == compile_module.cache_key()
    assert compile_module.numba_cache_dir().name == f"fast_{base}"
    keys = {base}
    for name in ("dop853.py", "impact.py", "layout.py"):
        path = copy / name
        original = path.read_text()
        path.write_text(original.replace("\n\n", "\n\n# another comment\n", 1))
        keys.add(compile_module.sources_key(copy))
        path.write_text(original)
    assert compile_module.sources_key(copy) == base
    monkeypatch.setattr(layout, "MODE_STICK", layout.MODE_LIFT)
    keys.add(compile_module.sources_key(copy))
    monkeypatch.undo()
    # the impact rule the kernels compile (model/impact_rule.py) is hashed too
    rule = tmp_path / "impact_rule.py"
    rule.write_text(compile_module.IMPACT_RULE.read_text().replace("\n\n", "\n\n# another comment\n", 1))
    monkeypatch.setattr(compile_module, "IMPACT_RULE", rule)
    keys.add(compile_module.sources_key(copy))
    assert len(keys) == 6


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
    the writers), so the workers of a sweep load them at once, and give the same results."""
    compile_module.load_kernels()  # compiled (the session's warm-up), and loaded here
    loaded = compile_module._LOADED

    def no_lock(path):
        raise AssertionError(f"took the lock {path}")

    monkeypatch.setattr(compile_module, "_LOADED", {})  # as in a fresh worker
    monkeypatch.setattr(compile_module, "_locked", no_lock)
    module, info = compile_module.load_kernels()
    assert info["compiled"] == [] and "run_steps" in info["ready"]
    assert info["key"] in loaded and info["path"] == loaded[info["key"]][1]["path"]
    g = prepare(RobotParams(radius=0.5), GaitParams(), calibrate_xi=16.27)
    x0 = cycle_start_state(g.biped, g.path, 1.1 * g.map.xi_c)
    fresh = simulator_class("fast")(g.biped, g.path, sample_rate=0.0).run(*x0, 2, record=False)
    monkeypatch.setattr(compile_module, "_LOADED", loaded)
    before = simulator_class("fast")(g.biped, g.path, sample_rate=0.0).run(*x0, 2, record=False)
    assert [s.xi_pre for s in fresh.steps] == [s.xi_pre for s in before.steps]


def test_loading_the_engine_s_key_and_layout_imports_no_numba():
    """``sim.compile`` (the key, whether the kernels are compiled), the kernels' package and their
    layout, and the passive walker's loader are importable without numba (the reference engine and
    the analytic map never import it)."""
    code = ("import sys\nfrom arcstudy.sim import compile as c, passive_compile as pc\n"
            "import arcstudy.sim.kernels, arcstudy.sim.kernels.layout\n"
            "c.cache_key(); c.is_compiled(); c.numba_cache_dir(); pc.passive_cache_dir()\n"
            "print('numba' in sys.modules)")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(REPO_ROOT), os.environ.get("PYTHONPATH")]))}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "False"
