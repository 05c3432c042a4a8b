"""``make bench``'s summary and metadata (no timing is asserted: speed is measured, not tested)."""

from __future__ import annotations

import re
from pathlib import Path

from arcstudy import bench


def test_summary_prints_each_target_and_marks_a_missed_one():
    report = {"real_time_factor": 812.5, "rhs_us": 0.2, "load_average_1min": {"real_time_factor": [1.5, 1.75]},
              "real_time_factor_runs": [{"real_time_factor": 812.5, "load_average_1min": [1.5, 1.75]}]}
    report["targets_met"] = bench.check_targets(report)
    printed = bench.summary_lines(report)
    lines = {line.split()[0]: line for line in printed if not line.startswith("real_time_factor in")}
    assert re.search(r"812\.5\s+>= 1000\s+MISSED\s+1\.5-1\.75", lines["real_time_factor"])
    assert re.search(r"0\.2\s+<= 10\s+ok", lines["rhs_us"])
    assert "not measured" in lines["cold_start_s"] and "<= 15" in lines["cold_start_s"]
    assert printed[-1] == "real_time_factor in each run: 812.5 (load 1.5-1.75)"


def test_a_front_in_time_counts_only_when_it_meets_every_point():
    report = {"optimize_front_s": 55.0, "optimize_front_points": 6, "optimize_front_ok": 0}
    assert bench.check_targets(report)["optimize_front_s"] is False
    report["optimize_front_ok"] = 6
    assert bench.check_targets(report)["optimize_front_s"] is True
    report["optimize_front_s"] = 61.0
    assert bench.check_targets(report)["optimize_front_s"] is False


def test_every_issue_23_figure_has_a_target():
    for key in ("real_time_factor", "mc_steps_per_s", "cold_start_s", "test_suite_s", "mfpt_eval_ms",
                "surrogate_within_10pct"):
        assert key in bench.TARGETS


def test_metadata_names_the_machine_and_the_commit():
    info = bench.machine_info()
    assert info["cpu_model"] and info["cpu_count"] >= 1
    assert re.fullmatch(r"[0-9a-f]{40}(\+dirty)?", bench.commit_of(info)), bench.commit_of(info)


def test_a_childs_peak_memory_is_its_own_not_the_parents_at_the_spawn():
    """The Monte Carlo figures' peak (``own_peak_mb`` read by the child) is the child's: wait4's
    ru_maxrss of the same child counts the parent's resident memory at the spawn (D320)."""
    import os
    import subprocess
    import sys

    import numpy as np

    from arcstudy.bench_scale import own_peak_mb

    held = np.ones(300 * 2**20 // 8)  # 300 MB resident in this process
    env = dict(os.environ, PYTHONPATH=str(Path(bench.__file__).resolve().parent.parent))
    child = subprocess.Popen([sys.executable, "-c", "from arcstudy.bench_scale import own_peak_mb; print(own_peak_mb())"],
                             stdout=subprocess.PIPE, text=True, env=env)
    out = child.stdout.read()
    _, status, usage = os.wait4(child.pid, 0)
    assert os.waitstatus_to_exitcode(status) == 0
    assert usage.ru_maxrss / 1024 > 300  # the figure that measured the parent
    assert float(out) < 100  # a bare interpreter and arcstudy.bench_scale
    assert own_peak_mb() > 300 and held[-1] == 1.0


def test_the_suite_is_timed_as_make_test_runs_it():
    """``test_suite_s`` times what CI runs: the bench's pytest arguments are ``make test``'s."""
    makefile = (Path(__file__).resolve().parent.parent / "Makefile").read_text()
    workers = re.search(r"^TEST_WORKERS \?= (\S+)$", makefile, re.M).group(1)
    line = re.search(r"^PYTEST := (.*)$", makefile, re.M).group(1).replace("$(TEST_WORKERS)", workers)
    assert line.split()[1:] == ["-m", "pytest", "-q", *bench.TEST_SUITE_ARGS]
    assert re.search(r"^test: .*\n\t\$\(PYTEST\)$", makefile, re.M)
