"""A dask cluster that loses a worker in the middle of a sweep loses no work: the scheduler re-runs
the lost worker's tasks elsewhere, and the table equals a clean local run's (no point lost, none
duplicated)."""

from __future__ import annotations

import os
import threading
import time

import pandas as pd
import pytest

from arcstudy import bench
from arcstudy.sweep import parse_config, run_sweep, runner

RADII = [round(0.02 * i, 3) for i in range(40)]


def _calls(log) -> int:
    return len(log.read_text().splitlines()) if log.exists() else 0


@pytest.mark.slow
def test_killed_dask_worker_loses_no_point(tmp_path, fake_studies, monkeypatch):
    """Batches of 8 points of 0.1 s, committed every 0.15 s of work: the killed worker's batch had
    committed some of its points before it died, and its rerun commits them again; each is written
    once."""
    distributed = pytest.importorskip("distributed")
    monkeypatch.setattr(runner, "COMMIT_SECONDS", 0.15)  # read when a batch is submitted
    config = parse_config({"study": "fake_clean", "sweep": {"radius": RADII}, "run": {"batch_size": 8}},
                          default_name="cluster")
    clean = run_sweep(config, tmp_path / "clean", workers=1, progress=False).read_table()

    log = tmp_path / "calls.log"
    monkeypatch.setenv("ARCSTUDY_FAKE_LOG", str(log))
    monkeypatch.setenv("ARCSTUDY_FAKE_SLEEP", "0.1")  # 40 points x 0.1 s: the kill lands mid-sweep
    killed: dict = {}
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        pids = client.run(os.getpid)
        victim = sorted(pids)[0]

        def kill_when_started():
            deadline = time.monotonic() + 60
            while _calls(log) < 10 and time.monotonic() < deadline:
                time.sleep(0.01)
            killed["calls_before"] = _calls(log)
            os.kill(pids[victim], 9)  # SIGKILL: no clean shutdown, its running task is lost
            killed["at"] = time.monotonic()

        killer = threading.Thread(target=kill_when_started, daemon=True)
        killer.start()
        result = run_sweep(config, tmp_path / "dask", backend="dask", scheduler=cluster.scheduler_address,
                           progress=False)
        finished = time.monotonic()
        killer.join(timeout=5)

    assert "at" in killed and killed["at"] < finished, "the worker must die while the sweep runs"
    assert killed["calls_before"] < len(RADII)
    pd.testing.assert_frame_equal(result.read_table(), clean)
    assert result.points == len(RADII) and result.computed == len(RADII)
    # The lost batch ran again elsewhere: at least every point once, and never a row twice.
    assert _calls(log) > len(RADII), log.read_text()
    assert result.read_table()["point"].is_unique


@pytest.mark.slow
def test_dask_runs_the_monte_carlo_and_gives_the_loky_table(tmp_path):
    """The terrain study (columns, four tables with record: true) on a LocalCluster of 2 workers:
    every table equals the one-process run's, value by value."""
    distributed = pytest.importorskip("distributed")
    config = parse_config({"study": "terrain", "terrain": {"height_std": [0.0, 0.012], "runs": 3, "max_steps": 12,
                                                           "markov": False, "gsn_steps": 3, "record": True},
                           "sweep": {"radius": [0.2, 0.5, 0.8]}, "run": {"batch_size": 1}}, default_name="mc")
    local = run_sweep(config, tmp_path / "local", workers=1, progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        dask = run_sweep(config, tmp_path / "dask", backend="dask", scheduler=cluster.scheduler_address,
                         progress=False)
    assert set(dask.manifest["tables"]) == {"terrain", "terrain_runs", "terrain_survival", "terrain_steps"}
    for file in local.manifest["tables"].values():
        pd.testing.assert_frame_equal(pd.read_parquet(dask.out_dir / file), pd.read_parquet(local.out_dir / file),
                                      check_exact=True)


def test_the_cluster_bench_tells_equal_tables_from_different_ones():
    """``bench.tables_equal``: equal frames are equal; a changed value, a changed dtype or a table
    missing from one run is not."""
    table = pd.DataFrame({"radius": [0.2, 0.5], "steps": [12, 40], "censored": [False, True]})
    assert bench.tables_equal({"terrain_runs": table}, {"terrain_runs": table.copy()}) == {"terrain_runs": True}
    changed = table.copy()
    changed.loc[1, "steps"] = 41
    assert bench.tables_equal({"terrain_runs": table}, {"terrain_runs": changed}) == {"terrain_runs": False}
    assert not bench.tables_equal({"t": table}, {"t": table.astype({"steps": float})})["t"]
    assert bench.tables_equal({"a": table, "b": table}, {"a": table}) == {"a": True, "b": False}


@pytest.mark.slow
def test_the_cluster_bench_runs_a_small_sweep_on_one_and_two_workers(tmp_path):
    """``bench.cluster_figures`` on a small terrain sweep (3 radii x 6 walks): each run on its own
    LocalCluster, every table equal between 1 and 2 workers, the walks and steps counted from the
    runs table, and the efficiency t1 / (2 t2) of the two sweeps' wall times."""
    pytest.importorskip("distributed")
    config = parse_config({"study": "terrain", "terrain": {"height_std": 0.012, "runs": 6, "max_steps": 10,
                                                           "markov": False, "mc_rtol": 1e-6, "seed": 3},
                           "sweep": {"radius": [0.2, 0.5, 0.8]}}, default_name="bench-cluster-small")
    figures = bench.cluster_figures(tmp_path, False, config)
    details = figures["cluster_details"]
    assert details["tables_equal"]
    assert details["tables_compared"] == {"terrain": True, "terrain_runs": True, "terrain_survival": True}
    assert details["points"] == 3 and details["walks"] == 18
    one = run_sweep(config, tmp_path / "loky", workers=1, progress=False, force=True)
    runs = pd.read_parquet(one.out_dir / "terrain_runs.parquet")
    assert details["steps"] == int(runs["steps"].sum() + (~runs["censored"]).sum()) > 0
    expected = details["wall_1_worker_s"] / (2 * details["wall_2_workers_s"])
    assert figures["cluster_efficiency_2_workers"] == pytest.approx(expected, rel=1e-2)
    # the components beside the figure: one CPU time per worker, the submitting process's, and the
    # host's own 1- against 2-process scaling on the same walks (positive times, a ratio in (0, 4))
    assert [len(details["workers_cpu_s"][n]) for n in (1, 2)] == [1, 2]
    assert all(t > 0 for n in (1, 2) for t in details["workers_cpu_s"][n]) and details["driver_cpu_s"][2] > 0
    scaling = details["machine_scaling"]
    assert len(scaling["2_process"]["wall_s"]) == 2 and 0 < scaling["scaling"] < 4
