"""Resume refuses code it did not run with: the saved points of an interrupted sweep were computed by
some code; a rerun with other code (edited sources, another commit, another model) is refused, naming
what changed, and --force resumes anyway, recording the change in the manifest."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from click.testing import CliRunner

from arcstudy.cli import main
from arcstudy.sweep import runner as runner_module
from arcstudy.sweep.config import parse_config
from arcstudy.sweep.runner import CodeChangedError, SweepInterrupted, code_changes, run_sweep

PACKAGE = Path(runner_module.__file__).resolve().parents[1]


@pytest.fixture
def package_copy(tmp_path, monkeypatch):
    """A copy of the arcstudy sources whose files the code identity hashes (the check reads them)."""
    copy = tmp_path / "arcstudy"
    shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__"))
    monkeypatch.setattr(runner_module, "SOURCE_ROOT", copy)
    return copy


def test_resume_after_a_source_change_is_refused_and_force_resumes(tmp_path, fake_studies, monkeypatch,
                                                                    package_copy):
    config_text = "study: fake\nsweep: {radius: [0.1, 0.2, 0.4, 0.5, 0.6]}\n"
    config_path = tmp_path / "edit.yaml"
    config_path.write_text(config_text)
    config = parse_config({"study": "fake", "sweep": {"radius": [0.1, 0.2, 0.4, 0.5, 0.6]}}, default_name="edit")
    monkeypatch.setenv("ARCSTUDY_FAKE_INTERRUPT", "0.5")
    with pytest.raises(SweepInterrupted):
        run_sweep(config, tmp_path / "out", batch_size=1, progress=False)
    monkeypatch.delenv("ARCSTUDY_FAKE_INTERRUPT")

    edited = package_copy / "studies" / "stability" / "point.py"
    edited.write_text(edited.read_text() + "\n# an edit after the interruption\n")
    with pytest.raises(CodeChangedError) as refused:
        run_sweep(config, tmp_path / "out", progress=False)
    assert "package sources changed: studies/stability/point.py (edited)" in str(refused.value)
    assert "--force" in str(refused.value)

    cli = CliRunner().invoke(main, ["sweep", str(config_path), "--out", str(tmp_path / "out"), "-q"])
    assert cli.exit_code == 2 and "studies/stability/point.py (edited)" in cli.stderr and "Traceback" not in cli.output

    result = run_sweep(config, tmp_path / "out", progress=False, force=True)
    assert (result.resumed, result.computed) == (3, 2)  # points 0..2 were saved before the radius 0.5
    manifest = json.loads(result.manifest_path.read_text())
    assert manifest["resumed_across_code_changes"] == ["package sources changed: studies/stability/point.py (edited)"]


def test_unchanged_code_resumes_without_force(tmp_path, fake_studies, monkeypatch, package_copy):
    config = parse_config({"study": "fake", "sweep": {"radius": [0.1, 0.5]}}, default_name="same")
    monkeypatch.setenv("ARCSTUDY_FAKE_INTERRUPT", "0.5")
    with pytest.raises(SweepInterrupted):
        run_sweep(config, tmp_path / "out", batch_size=1, progress=False)
    monkeypatch.delenv("ARCSTUDY_FAKE_INTERRUPT")
    result = run_sweep(config, tmp_path / "out", progress=False)
    assert result.resumed == 1 and "resumed_across_code_changes" not in result.manifest


def test_code_changes_names_commit_files_and_model():
    old = {"git_commit": "a" * 40, "source_hash": "1", "derivation_hash": "d1",
           "source_files": {"x.py": "1", "gone.py": "2"}}
    new = {"git_commit": "b" * 40, "source_hash": "2", "derivation_hash": "d2",
           "source_files": {"x.py": "3", "new.py": "4"}}
    assert code_changes(old, new) == [
        f"git commit {'a' * 12} -> {'b' * 12}",
        "package sources changed: gone.py (removed), new.py (added), x.py (edited)",
        "model derivation hash d1 -> d2",
    ]
    assert code_changes(new, dict(new)) == []


def test_provenance_names_the_compiler_versions_and_code_hashes(tmp_path, fake_studies):
    result = run_sweep(parse_config({"study": "fake_clean"}, default_name="p"), tmp_path, progress=False)
    assert {"numba", "llvmlite"} <= set(result.manifest["versions"])
    assert len(result.manifest["source_hash"]) == 16 and result.manifest["derivation_hash"]
