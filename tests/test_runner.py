"""The runner: failed points are rows, results do not depend on workers or interruptions, resume
recomputes nothing, a folder of another config is refused, provenance is stored."""

from __future__ import annotations

import json
import math
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pyarrow.parquet as pq
import pytest
from conftest import REPO_ROOT, subprocess_env

from arcstudy.sweep import (
    OutputConflictError,
    SweepError,
    SweepInterrupted,
    config_hash,
    parse_config,
    read_provenance,
    run_sweep,
)
from arcstudy.sweep.store import PARTS_DIR

RADII = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9]


def fake_config(name="fake-sweep", **gait):
    return parse_config({"study": "fake", "gait": gait,
                         "sweep": {"radius": RADII, "step_angle": [0.12, 0.24]}}, default_name=name)


def _logged(path: Path) -> list[tuple[float, float]]:
    if not path.exists():
        return []
    return [tuple(map(float, line.split())) for line in path.read_text().splitlines()]


def _saved_points(folder: Path) -> set[int]:
    points = set()
    for part in (folder / PARTS_DIR).glob("part-*.json"):
        try:
            points.update(json.loads(part.read_text())["points"])
        except (OSError, ValueError):
            pass  # discarded meanwhile
    return points


def test_failed_point_is_an_error_row(tmp_path, fake_studies):
    result = run_sweep(fake_config(), tmp_path, progress=False)
    table = result.read_table()
    assert len(table) == 20 and list(table["point"]) == list(range(20))
    assert list(table.columns[:3]) == ["point", "radius", "step_angle"]
    assert list(table.columns[-2:]) == ["status", "error"]

    failed = table[table["radius"] == fake_studies.FAIL_RADIUS]
    assert list(failed["status"]) == ["error", "error"]
    assert list(failed["error"]) == ["ValueError: no gait at radius 0.3"] * 2
    assert failed["value"].isna().all() and failed["case"].isna().all()
    assert list(failed["step_angle"]) == [0.12, 0.24]  # the coordinates are kept

    fine = table[table["status"] == "ok"]
    assert (fine["error"] == "").all()
    assert fine["value"].notna().all()
    expected = [math.sin(3 * r + 1) * a * 15.0 for r, a in zip(fine["radius"], fine["step_angle"])]
    assert list(fine["value"]) == pytest.approx(expected, rel=1e-15)
    assert table["steps"].dtype.kind == "f"  # ints with NaN for the failed rows

    assert result.status_counts == {"ok": 16, "error": 2, "impact_inadmissible": 2}
    assert result.failures == {"error": 2, "impact_inadmissible": 2}
    assert result.failed == 4 and not result.ok
    assert not (result.out_dir / PARTS_DIR).exists()


@pytest.mark.slow
def test_same_table_for_any_workers_and_batching(tmp_path, fake_studies):
    config = fake_config()
    one = run_sweep(config, tmp_path / "w1", workers=1, progress=False).read_table()
    two = run_sweep(config, tmp_path / "w2", workers=2, progress=False).read_table()
    batched = run_sweep(config, tmp_path / "b3", workers=2, batch_size=3, progress=False).read_table()
    pd.testing.assert_frame_equal(one, two)
    pd.testing.assert_frame_equal(one, batched)


def test_study_options_reach_the_study(tmp_path, fake_studies):
    base = run_sweep(fake_config(), tmp_path / "a", progress=False).read_table()
    scaled_config = parse_config({"study": "fake", "fake": {"scale": 2.0},
                                  "sweep": {"radius": RADII, "step_angle": [0.12, 0.24]}}, default_name="s")
    scaled = run_sweep(scaled_config, tmp_path / "b", progress=False).read_table()
    pd.testing.assert_series_equal(scaled["value"], 2.0 * base["value"])


@pytest.mark.parametrize("in_kernel", [False, True], ids=["python", "numba-kernel"])
def test_resume_after_interrupt_in_process(tmp_path, fake_studies, monkeypatch, in_kernel):
    """Ctrl-C (here raised by the study at radius 0.5) keeps finished points; a rerun does the rest.

    ``numba-kernel``: the Ctrl-C arrives as the SystemError a numba kernel returns it as; it must
    still stop the sweep, not become an "error" row of that point.
    """
    config = fake_config()
    if in_kernel:
        monkeypatch.setenv("ARCSTUDY_FAKE_INTERRUPT_IN_KERNEL", "1")
    clean = run_sweep(config, tmp_path / "clean", progress=False).read_table()

    log = tmp_path / "calls.log"
    monkeypatch.setenv("ARCSTUDY_FAKE_LOG", str(log))
    monkeypatch.setenv("ARCSTUDY_FAKE_INTERRUPT", "0.5")
    with pytest.raises(SweepInterrupted) as caught:
        run_sweep(config, tmp_path / "out", batch_size=1, progress=False)
    folder = tmp_path / "out" / config.name
    assert caught.value.done == 10 and caught.value.total == 20  # points 0..9 precede radius 0.5
    assert _saved_points(folder) == set(range(10))
    assert not (folder / "fake.parquet").exists()

    monkeypatch.delenv("ARCSTUDY_FAKE_INTERRUPT")
    first_calls = len(_logged(log))
    result = run_sweep(config, tmp_path / "out", progress=False)
    assert (result.resumed, result.computed) == (10, 10)
    assert len(_logged(log)) - first_calls == 10
    assert {r for r, _ in _logged(log)[first_calls:]} == {0.5, 0.6, 0.7, 0.8, 0.9}
    pd.testing.assert_frame_equal(result.read_table(), clean)


@pytest.mark.slow
def test_resume_after_sigint_of_the_cli(tmp_path):
    """SIGINT to a real `arcstudy sweep` process; the rerun computes only the points not saved."""
    config_path = tmp_path / "slow.yaml"
    config_path.write_text("study: fake\nsweep:\n  radius: {start: 0.0, stop: 0.95, num: 20}\n"
                           "  step_angle: [0.12, 0.24]\n")
    command = [sys.executable, "-m", "arcstudy.cli", "sweep", str(config_path), "--quiet", "--batch-size", "1"]
    out, clean_out = tmp_path / "out", tmp_path / "clean"
    folder = out / "slow"
    first_log, second_log = tmp_path / "first.log", tmp_path / "second.log"

    # A child inherits its parent's signal mask and ignored signals: whatever earlier tests left in
    # this process (loky blocks SIGINT around a spawn), the CLI must start as a terminal would start it.
    inherited = (signal.getsignal(signal.SIGINT), signal.pthread_sigmask(signal.SIG_BLOCK, []))
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    child = subprocess.Popen([*command, "--out", str(out), "--workers", "2"], cwd=REPO_ROOT,
                             env=subprocess_env(ARCSTUDY_FAKE_SLEEP="0.2", ARCSTUDY_FAKE_LOG=str(first_log)),
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    signal.signal(signal.SIGINT, previous)
    deadline = time.monotonic() + 60
    while len(_saved_points(folder)) < 6 and time.monotonic() < deadline and child.poll() is None:
        time.sleep(0.02)
    running = child.poll() is None
    saved_before = len(_saved_points(folder))
    child.send_signal(signal.SIGINT)
    _, stderr = child.communicate(timeout=60)
    assert running, f"the sweep ended before the SIGINT ({saved_before} points saved): {stderr}"
    assert child.returncode == 130, (f"{saved_before} points saved at the SIGINT; this process's SIGINT "
                                     f"handler and blocked signals were {inherited}; {stderr}")
    assert "interrupted" in stderr and "Traceback" not in stderr
    saved = _saved_points(folder)
    assert 6 <= len(saved) < 40
    assert not (folder / "fake.parquet").exists()

    rerun = subprocess.run([*command, "--out", str(out)], cwd=REPO_ROOT, capture_output=True, text=True,
                           env=subprocess_env(ARCSTUDY_FAKE_LOG=str(second_log)), timeout=120)
    assert rerun.returncode == 3, rerun.stderr  # the fake study raises at some points on purpose
    assert f"({len(saved)} resumed)" in rerun.stdout
    clean = subprocess.run([*command, "--out", str(clean_out)], cwd=REPO_ROOT, capture_output=True, text=True,
                           env=subprocess_env(), timeout=120)
    assert clean.returncode == 3, clean.stderr

    resumed_table = pd.read_parquet(folder / "fake.parquet")
    pd.testing.assert_frame_equal(resumed_table, pd.read_parquet(clean_out / "slow" / "fake.parquet"))
    # Saved points were not computed again; every other point was computed once.
    recomputed = {(r, a) for r, a in _logged(second_log)}
    coords = {(row.radius, row.step_angle) for row in resumed_table.itertuples() if row.point in saved}
    assert not recomputed & coords
    assert len(_logged(second_log)) == 40 - len(saved)
    assert not (folder / PARTS_DIR).exists()


def test_other_config_in_same_folder_is_refused(tmp_path, fake_studies):
    run_sweep(fake_config(), tmp_path, progress=False)
    other = fake_config(torso_angle=-0.03)
    with pytest.raises(OutputConflictError, match="different config"):
        run_sweep(other, tmp_path, progress=False)
    assert read_provenance(tmp_path / "fake-sweep" / "fake.parquet")["config_hash"] == config_hash(fake_config())
    result = run_sweep(other, tmp_path, progress=False, force=True)
    assert result.config_hash == config_hash(other)


def test_other_config_over_unfinished_parts_is_refused(tmp_path, fake_studies, monkeypatch):
    monkeypatch.setenv("ARCSTUDY_FAKE_INTERRUPT", "0.2")
    with pytest.raises(SweepInterrupted):
        run_sweep(fake_config(), tmp_path, batch_size=1, progress=False)
    monkeypatch.delenv("ARCSTUDY_FAKE_INTERRUPT")
    other = fake_config(torso_angle=-0.03)
    with pytest.raises(OutputConflictError, match="unfinished parts"):
        run_sweep(other, tmp_path, progress=False)
    result = run_sweep(other, tmp_path, progress=False, force=True)
    assert (result.resumed, result.computed) == (0, 20)


def test_rerun_of_a_finished_sweep_recomputes(tmp_path, fake_studies):
    config = fake_config()
    first = run_sweep(config, tmp_path, progress=False)
    second = run_sweep(config, tmp_path, progress=False)
    assert second.computed == 20
    pd.testing.assert_frame_equal(first.read_table(), second.read_table())


def test_changed_config_refused_through_cli(tmp_path, fake_studies):
    from click.testing import CliRunner

    from arcstudy.cli import main

    path = tmp_path / "cfg.yaml"
    path.write_text("study: fake_clean\nsweep: {radius: [0.1, 0.2]}\n")
    out = tmp_path / "out"
    runner = CliRunner()
    assert runner.invoke(main, ["sweep", str(path), "--out", str(out), "-q"]).exit_code == 0
    path.write_text("study: fake_clean\nsweep: {radius: [0.1, 0.3]}\n")
    refused = runner.invoke(main, ["sweep", str(path), "--out", str(out), "-q"])
    assert refused.exit_code == 2
    assert refused.stderr.startswith("error: ") and "--force" in refused.stderr and "Traceback" not in refused.output
    assert list(pd.read_parquet(out / "cfg" / "clean.parquet")["radius"]) == [0.1, 0.2]
    forced = runner.invoke(main, ["sweep", str(path), "--out", str(out), "-q", "--force"])
    assert forced.exit_code == 0, forced.output
    assert list(pd.read_parquet(out / "cfg" / "clean.parquet")["radius"]) == [0.1, 0.3]


PROVENANCE_KEYS = {"config", "config_hash", "arcstudy_version", "git_commit", "git_dirty", "source_hash",
                   "derivation_hash", "versions", "solver"}


def test_provenance_in_parquet_and_manifest(tmp_path, fake_studies):
    config = fake_config()
    result = run_sweep(config, tmp_path, workers=1, progress=False)

    metadata = pq.read_schema(result.table_path).metadata
    assert b"pandas" in metadata and b"arcstudy" in metadata  # merged, not replaced
    stored = json.loads(metadata[b"arcstudy"])
    assert PROVENANCE_KEYS <= set(stored)
    assert stored["config_hash"] == config_hash(config)
    assert stored["config"]["sweep"] == {"radius": RADII, "step_angle": [0.12, 0.24]}
    assert stored["config"]["gait"]["friction"] is None  # no limit; strict JSON, no Infinity
    assert stored["solver"] == {"nodes": 7}
    assert {"python", "numpy", "scipy", "sympy", "pandas", "pyarrow"} <= set(stored["versions"])
    commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=REPO_ROOT, capture_output=True, text=True).stdout.strip()
    assert stored["git_commit"] == (commit or "unknown")

    manifest = json.loads(result.manifest_path.read_text())
    assert PROVENANCE_KEYS <= set(manifest)
    assert {key: manifest[key] for key in PROVENANCE_KEYS} == stored
    assert manifest["name"] == "fake-sweep" and manifest["study"] == "fake"
    assert manifest["tables"] == {"fake": "fake.parquet"}
    assert manifest["points"] == 20
    assert manifest["failed"] == {"error": 2, "impact_inadmissible": 2}
    assert manifest["workers"] == 1 and manifest["wall_time_s"] >= 0
    assert manifest["created"].endswith("+00:00")


def test_unknown_backend_is_refused_before_anything_is_written(tmp_path, fake_studies):
    with pytest.raises(SweepError, match="unknown backend"):
        run_sweep(fake_config(), tmp_path, backend="spark", progress=False)
    assert not (tmp_path / "fake-sweep").exists()


def test_dask_backend_without_distributed_is_a_clear_error(tmp_path, fake_studies, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # makes `import distributed` fail
    with pytest.raises(SweepError, match=r"needs the 'distributed' package"):
        run_sweep(fake_config(), tmp_path, backend="dask", progress=False)
    assert not (tmp_path / "fake-sweep").exists()


def test_extra_studies_from_environment(monkeypatch):
    from arcstudy.sweep import registry

    monkeypatch.setenv(registry.EXTRA_STUDIES_ENV, "_fake_study:FAKE_STUDIES")
    assert {"stability", "fake", "fake_clean"} <= set(registry.available_studies())
    monkeypatch.setenv(registry.EXTRA_STUDIES_ENV, "")
    assert set(registry.available_studies()) == set(registry.STUDIES)


@pytest.mark.slow
def test_dask_backend_matches_local_run(tmp_path, fake_studies):
    distributed = pytest.importorskip("distributed")
    config = fake_config()
    local = run_sweep(config, tmp_path / "local", workers=1, progress=False).read_table()
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        result = run_sweep(config, tmp_path / "dask", backend="dask", scheduler=cluster.scheduler_address,
                           progress=False)
        with distributed.Client(cluster) as client:  # each worker ran _ready_worker before its batches
            frozen = client.run(lambda: __import__("gc").get_freeze_count())
    pd.testing.assert_frame_equal(result.read_table(), local)
    assert result.manifest["backend"] == "dask"
    assert len(frozen) == 2 and all(count > 0 for count in frozen.values()), frozen


def test_the_local_dask_cluster_of_a_sweep_runs_light_workers():
    """The local cluster ``run_sweep`` starts itself (no ``--scheduler``) gives its workers
    ``DASK_WORKER_CONFIG``: no statistical profiler, slow tick and system monitor (D383)."""
    pytest.importorskip("distributed")
    from arcstudy.sweep.runner import DASK_WORKER_CONFIG, _dask_client

    client = _dask_client(None, 1)
    try:
        seen = client.run(lambda keys: {key: __import__("dask").config.get(key) for key in keys},
                          list(DASK_WORKER_CONFIG))
    finally:
        cluster = client.cluster
        client.close()
        cluster.close()
    assert list(seen.values()) == [DASK_WORKER_CONFIG]
    assert DASK_WORKER_CONFIG["distributed.worker.profile.enabled"] is False


def _points(indices):
    from arcstudy.sweep.config import Point

    return [Point(index=i, coords={"radius": 0.0}, robot=None, gait=None) for i in indices]


def test_guided_batches_shrink_to_the_end_and_keep_each_point_once_in_order():
    """Automatic batches (``guided_size``) start at the size ``_auto_batch_size`` chooses for the
    whole sweep and shrink as it nears its end, down to the smallest allowed; each batch is a run of
    consecutive points, every missing point is in exactly one, in order; a size asked for is kept."""
    from arcstudy.sweep.runner import _auto_batch_size, _batches, guided_size

    missing = [i for i in range(200) if not 50 <= i < 60]  # a resume: points 50-59 are saved
    batches = _batches(_points(missing), guided_size(2, 256, 1))
    assert [p.index for batch in batches for p in batch] == missing
    assert all(batch[-1].index - batch[0].index == len(batch) - 1 for batch in batches)
    sizes = [len(batch) for batch in batches]
    assert sizes[0] == _auto_batch_size(len(missing), 2) == 12
    assert sizes[4] == 5 and batches[5][0].index == 60  # the gap cuts a batch short
    after_gap = sizes[5:]
    assert after_gap == sorted(after_gap, reverse=True) and after_gap[-16:] == [1] * 16
    # fast points: never below the smallest size but for the last batch (what is left)
    fast = [len(b) for b in _batches(_points(range(1000)), guided_size(2, 256, 16))]
    assert sum(fast) == 1000 and fast[0] == 63 and min(fast[:-1]) == 16 and fast[-1] <= 16
    assert [len(b) for b in _batches(_points(range(10)), 3)] == [3, 3, 3, 1]


@pytest.mark.slow
def test_run_sweep_warms_a_studys_kernels_once_before_its_workers(tmp_path, fake_studies, monkeypatch):
    import dataclasses

    from arcstudy.sweep import registry

    calls = []
    monkeypatch.setattr(fake_studies, "warm_kernels", lambda: calls.append("warm"), raising=False)
    spec = dataclasses.replace(fake_studies.FAKE_STUDIES["fake_clean"], warm_up="_fake_study:warm_kernels")
    monkeypatch.setitem(registry.STUDIES, "fake_clean", spec)
    config = parse_config({"study": "fake_clean", "sweep": {"radius": RADII}}, default_name="warm")
    run_sweep(config, tmp_path, workers=2, progress=False)
    assert calls == ["warm"]  # once, in this process, whatever the workers



def _part_ranges(folder: Path) -> list[list[int]]:
    return sorted(json.loads(p.read_text())["points"] for p in (folder / PARTS_DIR).glob("part-*.json"))


def test_one_worker_commits_consecutive_batches_together(tmp_path, fake_studies):
    """One worker, automatic batches (``_run_here``): the points of consecutive batches go into one
    part, a part is cut where the batches are not consecutive (a resume's gap), and what is not
    committed yet is committed when the caller stops between two batches (closing, as on Ctrl-C)."""
    from arcstudy.sweep.config import coordinate_columns, expand
    from arcstudy.sweep.runner import _run_here

    config = fake_config()
    points = expand(config)
    batches = [points[0:3], points[3:5], points[8:10], points[10:11], points[14:16]]
    folder = tmp_path / "here"
    run = _run_here(batches, config.spec, config.options, folder, coordinate_columns(config), 3600.0)
    assert [p["point"] for p in next(run)] == [0, 1, 2]
    assert not (folder / PARTS_DIR).exists() or _part_ranges(folder) == []  # nothing committed yet
    assert [p["point"] for p in next(run)] == [3, 4]
    assert [p["point"] for p in next(run)] == [8, 9]  # the gap before 8 commits 0-4
    assert _part_ranges(folder) == [[0, 1, 2, 3, 4]]
    assert [p["point"] for p in next(run)] == [10]
    run.close()  # the caller stops here: 8-10 are kept, 14-15 never ran
    assert _part_ranges(folder) == [[0, 1, 2, 3, 4], [8, 9, 10]]

    every = tmp_path / "every"  # no time between commits: a part after each point (chunk)
    assert sum(len(b) for b in _run_here(batches[:2], config.spec, config.options, every,
                                          coordinate_columns(config), 0.0)) == 5
    assert _part_ranges(every) == [[0], [1], [2], [3], [4]]


def test_one_worker_interrupted_keeps_its_uncommitted_points_and_resumes(tmp_path, fake_studies, monkeypatch):
    """Ctrl-C in a one-worker sweep of automatic batches: the points finished in earlier batches and
    not yet committed (no COMMIT_SECONDS had passed) are committed, in one part; the resume computes
    only the rest and its table equals a clean run's. With a batch size asked for, each batch is a part."""
    config = fake_config()
    clean = run_sweep(config, tmp_path / "clean", progress=False).read_table()
    monkeypatch.setenv("ARCSTUDY_FAKE_INTERRUPT", "0.5")
    with pytest.raises(SweepInterrupted) as caught:
        run_sweep(config, tmp_path / "out", progress=False)
    folder = tmp_path / "out" / config.name
    assert caught.value.done == 10 and _part_ranges(folder) == [list(range(10))]
    with pytest.raises(SweepInterrupted):
        run_sweep(config, tmp_path / "asked", batch_size=4, progress=False)
    assert _part_ranges(tmp_path / "asked" / config.name) == [[0, 1, 2, 3], [4, 5, 6, 7], [8, 9]]

    monkeypatch.delenv("ARCSTUDY_FAKE_INTERRUPT")
    result = run_sweep(config, tmp_path / "out", progress=False)
    assert (result.resumed, result.computed) == (10, 10)
    pd.testing.assert_frame_equal(result.read_table(), clean)


def test_several_workers_take_the_solver_settings_from_a_worker(tmp_path, fake_studies, monkeypatch):
    """With two loky workers the provenance's solver settings are those a worker read as it was
    readied (``_ready_worker``): the sweep process never imports the study for them, and the table
    and its provenance are those of a one-worker run, which reads them itself."""
    config = fake_config()
    one = run_sweep(config, tmp_path / "one", workers=1, progress=False)
    spec_type = type(config.spec)
    original = spec_type.solver_settings

    def not_here(self):
        raise AssertionError("the sweep process imported the study for its solver settings")

    monkeypatch.setattr(spec_type, "solver_settings", not_here)  # this process only: workers are spawned
    two = run_sweep(config, tmp_path / "two", workers=2, progress=False)
    monkeypatch.setattr(spec_type, "solver_settings", original)
    stored = json.loads(pq.read_schema(two.table_path).metadata[b"arcstudy"])
    assert stored["solver"] == json.loads(pq.read_schema(one.table_path).metadata[b"arcstudy"])["solver"]
    assert stored["solver"] == original(config.spec) == {"nodes": 7}
    assert two.manifest["solver"] == stored["solver"]
    pd.testing.assert_frame_equal(two.read_table(), one.read_table())
