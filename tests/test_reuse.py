"""A finished sweep is reused when nothing that computed it changed (``sweep.reuse``), and only then.

A three-point stability sweep (the analytic map: milliseconds a point) is run once; each test then
changes one thing (the config, a source file of a study or of the report, a library version, a
table) and checks what ``why_not_current`` says and what ``run_sweep`` does.
"""

from __future__ import annotations

import copy
import os
import shutil

import pyarrow.parquet as pq
import pytest
from click.testing import CliRunner

from arcstudy.cli import main
from arcstudy.sweep.config import parse_config
from arcstudy.sweep.reuse import why_not_current
from arcstudy.sweep.runner import code_identity, library_versions, run_sweep

CONFIG = {"study": "stability", "sweep": {"radius": [0.0, 0.5, 1.0]}}


@pytest.fixture
def finished(tmp_path):
    """(config, result) of a finished sweep in tmp_path/out/reuse/."""
    config = parse_config(CONFIG, default_name="reuse")
    result = run_sweep(config, tmp_path / "out", progress=False)
    assert not result.reused and result.computed == 3
    return config, result


def _why(config, folder, identity=None, versions=None):
    return why_not_current(config, folder, identity or code_identity(with_files=True), versions or library_versions())


def test_an_unchanged_sweep_is_reused_untouched_and_force_recomputes(finished):
    config, first = finished
    table = first.table_path
    stamp = table.stat().st_mtime_ns
    again = run_sweep(config, first.out_dir.parent, progress=False)
    assert again.reused and again.computed == 0 and again.points == 3
    assert again.status_counts == first.status_counts and again.manifest == first.manifest
    assert table.stat().st_mtime_ns == stamp  # nothing rewritten
    forced = run_sweep(config, first.out_dir.parent, progress=False, force=True)
    assert not forced.reused and forced.computed == 3
    assert run_sweep(config, first.out_dir.parent, progress=False, reuse=False).computed == 3


def test_a_changed_robot_is_not_the_same_result(finished):
    config, result = finished
    heavier = parse_config({**CONFIG, "robot": {"torso": {"mass": 20.0}}}, default_name="reuse")
    assert _why(heavier, result.out_dir) == "the config or robot changed"
    assert _why(config, result.out_dir) is None


def test_a_study_source_change_reruns_a_report_change_does_not(finished):
    config, result = finished
    identity = code_identity(with_files=True)
    files = identity["source_files"]
    assert "studies/stability/point.py" in files and "report/build.py" in files
    for edited, expected in (("report/build.py", None), ("cli.py", None),
                             ("studies/stability/point.py", "code changed: studies/stability/point.py edited"),
                             ("model/biped.py", "code changed: model/biped.py edited")):
        changed = copy.deepcopy(identity)
        changed["source_files"][edited] = "0" * 16
        assert _why(config, result.out_dir, changed) == expected, edited
    added = copy.deepcopy(identity)
    added["source_files"]["studies/new_study.py"] = "1" * 16
    assert _why(config, result.out_dir, added) == "code changed: studies/new_study.py added"
    other_model = {**identity, "derivation_hash": "another"}
    assert _why(config, result.out_dir, other_model) == "the model derivation changed"
    assert _why(config, result.out_dir, versions={**library_versions(), "numpy": "0.1"}).startswith("numpy ")


def test_an_incomplete_or_foreign_folder_is_recomputed(finished, tmp_path):
    config, result = finished
    folder = result.out_dir
    (folder / ".parts").mkdir()
    assert _why(config, folder) == "a rerun of it is unfinished"
    (folder / ".parts").rmdir()

    table = pq.read_table(result.table_path)
    pq.write_table(table.slice(0, 2), result.table_path)  # the metadata kept, a row lost
    assert _why(config, folder) == "stability.parquet has 2 rows for 3 points"

    other = parse_config({**CONFIG, "sweep": {"radius": [0.2, 0.3, 0.4]}}, default_name="other")
    foreign = run_sweep(other, tmp_path / "elsewhere", progress=False)
    shutil.copy(foreign.table_path, result.table_path)
    assert _why(config, folder) == "stability.parquet is another config's"

    result.table_path.write_bytes(b"not parquet")
    assert _why(config, folder).startswith("stability.parquet is unreadable")
    os.remove(result.table_path)
    assert _why(config, folder) == "stability.parquet is missing"
    rerun = run_sweep(config, folder.parent, progress=False)
    assert not rerun.reused and rerun.computed == 3 and rerun.rerun_reason == "stability.parquet is missing"
    assert _why(config, folder) is None


def test_a_study_outside_the_package_is_never_reused(tmp_path, fake_studies):
    config = parse_config({"study": "fake_clean", "sweep": {"radius": [0.1, 0.2]}}, default_name="plugin")
    run_sweep(config, tmp_path, progress=False)
    again = run_sweep(config, tmp_path, progress=False)
    assert not again.reused and again.computed == 2
    assert "outside arcstudy" in again.rerun_reason


def test_the_cli_says_it_reused_in_one_line(tmp_path):
    path = tmp_path / "cli-reuse.yaml"
    path.write_text("study: stability\nsweep: {radius: [0.0, 0.5]}\n")
    out = tmp_path / "out"
    runner = CliRunner()
    first = runner.invoke(main, ["sweep", str(path), "--out", str(out), "-q"])
    assert first.exit_code == 0, first.output
    assert ": reused," not in first.stdout
    second = runner.invoke(main, ["sweep", str(path), "--out", str(out), "-q"])
    assert second.exit_code == 0, second.output
    lines = second.stdout.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("cli-reuse: reused, config, robot and code unchanged since ")
    assert lines[0].endswith(str(out / "cli-reuse" / "stability.parquet"))
    forced = runner.invoke(main, ["sweep", str(path), "--out", str(out), "-q", "--force"])
    assert forced.exit_code == 0 and ": reused," not in forced.stdout


def test_an_edited_config_is_refused_unless_replace_which_recomputes_it(tmp_path):
    path = tmp_path / "cli-edit.yaml"
    path.write_text("study: stability\nsweep: {radius: [0.0, 0.5]}\n")
    out = tmp_path / "out"
    runner = CliRunner()
    assert runner.invoke(main, ["sweep", str(path), "--out", str(out), "-q"]).exit_code == 0
    path.write_text("study: stability\nsweep: {radius: [0.0, 0.25, 0.5]}\n")  # edited: another config
    refused = runner.invoke(main, ["sweep", str(path), "--out", str(out), "-q"])
    assert refused.exit_code == 2 and "holds results of a different config" in refused.output
    assert pq.read_table(out / "cli-edit" / "stability.parquet").num_rows == 2  # untouched
    replaced = runner.invoke(main, ["sweep", str(path), "--out", str(out), "-q", "--replace"])
    assert replaced.exit_code == 0, replaced.output
    assert "recomputing and replacing them (--replace)" in replaced.output
    table = pq.read_table(out / "cli-edit" / "stability.parquet").to_pandas()
    assert sorted(table["radius"]) == [0.0, 0.25, 0.5]
    again = runner.invoke(main, ["sweep", str(path), "--out", str(out), "-q", "--replace"])
    assert again.exit_code == 0 and ": reused," in again.stdout  # current now: --replace reuses it


def test_make_report_rebuilds_the_page_only_when_a_manifest_or_the_code_is_newer(tmp_path):
    """The Makefile's page target (make -q: exit 0 when up to date, 1 when it would be rebuilt)."""
    import subprocess
    import time

    from conftest import REPO_ROOT

    config = tmp_path / "tiny.yaml"
    config.write_text("study: stability\nsweep: {radius: [0.0]}\n")
    manifest = tmp_path / "out" / "tiny" / "manifest.json"
    manifest.parent.mkdir(parents=True)
    manifest.write_text("{}")
    page = tmp_path / "index.html"
    page.write_text("<html></html>")  # newer than the package and the manifest
    args = ["make", "-q", str(page), f"REPORT_CONFIGS={config}", f"REPORT_OUT={tmp_path / 'out'}",
            f"REPORT_HTML={page}"]

    def up_to_date():
        done = subprocess.run(args, cwd=REPO_ROOT, capture_output=True, text=True, timeout=60)
        assert done.returncode in (0, 1), done.stderr
        return done.returncode == 0

    assert up_to_date()
    time.sleep(0.01)
    manifest.touch()  # a sweep that ran again rewrote its manifest
    assert not up_to_date()
