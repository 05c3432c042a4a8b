"""A cold cache's first sweep says what it waits for, and compiles only what its study needs."""

from __future__ import annotations

import subprocess
import sys
from types import SimpleNamespace

import pytest
from conftest import REPO_ROOT, subprocess_env

STABILITY = """name: cold
study: stability
sweep:
  radius: [0.0, 0.5]
"""


@pytest.mark.slow
def test_a_stability_sweep_on_an_empty_cache_derives_and_compiles_nothing(tmp_path):
    """The model is the committed generated module (no sympy at run time) and the analytic map
    needs no kernel: nothing to wait for, nothing said, nothing written to the cache."""
    config = tmp_path / "cold.yaml"
    config.write_text(STABILITY)
    cache = tmp_path / "cache"
    env = subprocess_env(ARCSTUDY_CACHE_DIR=str(cache))
    command = [sys.executable, "-m", "arcstudy.cli", "sweep", str(config), "--out", str(tmp_path / "out")]
    cold = subprocess.run(command, env=env, cwd=REPO_ROOT, capture_output=True, text=True)
    assert cold.returncode == 0, cold.stderr
    said = [line for line in cold.stderr.splitlines() if line.startswith("arcstudy:")]
    assert not any("deriv" in line or "compiling" in line for line in said), said
    assert not list(cache.glob("fast_*")) and not list(cache.glob("model_*"))
    warm = subprocess.run(command + ["--force"], env=env, cwd=REPO_ROOT, capture_output=True, text=True)
    assert warm.returncode == 0, warm.stderr
    assert not [line for line in warm.stderr.splitlines() if line.startswith("arcstudy:")]  # once


def test_compilation_is_logged_as_each_kernel_starts(monkeypatch, caplog):
    """``exercise`` with ``announce`` logs each entry point before its call and its time after
    (a stand-in module: the real ones take minutes to compile cold)."""
    import logging

    from arcstudy.sim import compile as compile_module

    calls = []
    monkeypatch.setattr(compile_module, "_dummy_arguments", lambda kern: {})
    monkeypatch.setattr(compile_module, "_call", lambda kern, name, a: calls.append(name))
    with caplog.at_level(logging.INFO, logger="arcstudy.cold_start"):
        compile_module.exercise(object(), ["run_steps"], announce=(1, 2))
    messages = [r.getMessage() for r in caplog.records]
    assert calls == ["run_steps"]
    assert messages[0].startswith("compiling numba kernel 1/2 run_steps (once per cache directory")
    assert messages[-1].startswith("  run_steps ready in")


def test_a_study_compiles_only_the_kernels_its_spec_names():
    """The analytic studies compile nothing; a simulating study the compiled step loop only, and
    only with engine: fast (the rest of the entry points compile on first call)."""
    from arcstudy.sim.compile import ENTRY_POINTS, STUDY_KERNELS
    from arcstudy.studies.spec import SIMULATOR_KERNELS
    from arcstudy.sweep.registry import STUDIES

    assert SIMULATOR_KERNELS == STUDY_KERNELS == ("run_steps",) and set(STUDY_KERNELS) < set(ENTRY_POINTS)
    simulating = {name for name, spec in STUDIES.items() if spec.kernels}
    assert simulating == {"basin", "simulation", "floquet", "optimize", "step_height", "terrain", "soft_contact"}
    for name, spec in STUDIES.items():
        assert set(spec.kernels) <= set(ENTRY_POINTS), name
        defaults = spec.options_model() if name != "soft_contact" else None
        if defaults is not None:
            assert spec.needed_kernels(defaults) == spec.kernels, name
    # the scipy reference engine is the tests' (D311), not a study option; MuJoCo needs no kernels
    with pytest.raises(ValueError, match="engine"):
        STUDIES["simulation"].options_model(engine="reference")
    assert STUDIES["simulation"].needed_kernels(SimpleNamespace(engine="mujoco")) == ()
