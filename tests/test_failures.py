"""Bugs are not physics: a point that raises is status "error" and exit 3, which `make report` refuses;
a physical outcome (impact_inadmissible, lift_off, ...) is a result, exit 1, which it accepts."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
from click.testing import CliRunner
from conftest import REPO_ROOT, subprocess_env

from arcstudy.cli import EXIT_FAILED_POINTS, EXIT_POINT_RAISED, main


@pytest.fixture
def runner():
    return CliRunner()


def _config(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / f"{name}.yaml"
    path.write_text(text)
    return path


def test_injected_type_error_is_status_error_and_exit_3(runner, tmp_path, fake_studies):
    config = _config(tmp_path, "typo", "study: typo\nsweep: {radius: [0.2, 0.4, 0.6, 0.8]}\n")
    result = runner.invoke(main, ["sweep", str(config), "--out", str(tmp_path / "out"), "-q"])
    assert result.exit_code == EXIT_POINT_RAISED == 3, result.output
    assert "2 point(s) raised" in result.stderr and "Traceback" not in result.output

    folder = tmp_path / "out" / "typo"
    table = pd.read_parquet(folder / "stability.parquet")
    assert table["status"].tolist() == ["ok", "ok", "error", "error"]
    assert table["error"][2].startswith("TypeError: unsupported operand")
    assert table["delta2"][:2].notna().all()  # the points without the bug are real results
    manifest = json.loads((folder / "manifest.json").read_text())
    assert [e["point"] for e in manifest["errors"]] == [2, 3]
    assert all("in typo_point" in e["traceback"] and e["traceback"].rstrip().splitlines()[-1].startswith("TypeError")
               for e in manifest["errors"])


def test_physical_outcome_is_exit_1_and_a_raise_wins(runner, tmp_path, fake_studies):
    physical = _config(tmp_path, "physical", "study: fake\nsweep: {radius: [0.2, 0.9]}\n")
    out = ["--out", str(tmp_path / "out"), "-q"]
    result = runner.invoke(main, ["sweep", str(physical), *out])
    assert result.exit_code == EXIT_FAILED_POINTS == 1, result.output
    typo = _config(tmp_path, "typo", "study: typo\nsweep: {radius: [0.6]}\n")
    both = runner.invoke(main, ["sweep", str(physical), str(typo), *out])
    assert both.exit_code == 3, both.output


def _make_report_sweep_command(config: Path, out: Path) -> str:
    """The sweep line of `make report`, as make expands it for these configs (make -n: nothing runs)."""
    bin_dir = Path(sys.executable).parent
    shown = subprocess.run(
        ["make", "-n", "-s", "report", f"REPORT_CONFIGS={config}", f"RESULTS={out}", f"BIN={bin_dir}"],
        cwd=REPO_ROOT, capture_output=True, text=True, check=True, timeout=60,
    ).stdout
    lines = [line for line in shown.splitlines() if line.split()[1:2] == ["sweep"]]
    assert len(lines) == 1, shown
    return lines[0]


@pytest.mark.parametrize(("study", "radii", "accepted"), [
    ("typo", "[0.6]", False),       # a bug: the report must not be built over it
    ("fake", "[0.2, 0.9]", True),   # impact_inadmissible at 0.9: a result, reported
    ("fake_clean", "[0.2]", True),
])
@pytest.mark.slow
def test_make_report_refuses_a_sweep_where_a_point_raised(tmp_path, study, radii, accepted):
    config = _config(tmp_path, study, f"study: {study}\nsweep: {{radius: {radii}}}\n")
    command = _make_report_sweep_command(config, tmp_path / "out").replace("--workers 2", "--workers 1")
    done = subprocess.run(["sh", "-c", command], cwd=REPO_ROOT, env=subprocess_env(), capture_output=True,
                          text=True, timeout=300)
    assert (done.returncode == 0) == accepted, (command, done.stdout, done.stderr)
    assert (tmp_path / "out" / study / "manifest.json").exists()  # the sweep did run
