"""The command line, driven through click's CliRunner: exit codes and what the user reads."""

from __future__ import annotations

import json

import pandas as pd
import pytest
from click.testing import CliRunner
from conftest import REPO_ROOT

from arcstudy.cli import main
from arcstudy.sweep.schema import schema_markdown

COMMANDS = ["sweep", "validate", "schema", "info", "report", "robot"]
PAPER_CONFIGS = sorted((REPO_ROOT / "configs" / "paper").glob("*.yaml")) + sorted(
    (REPO_ROOT / "configs" / "beyond-paper").glob("*.yaml"))
EXAMPLE_CONFIGS = sorted((REPO_ROOT / "configs" / "examples").glob("*.yaml"))


@pytest.fixture
def runner() -> CliRunner:
    return CliRunner()


@pytest.mark.parametrize("command", [[], *([c] for c in COMMANDS)])
def test_help(runner, command):
    result = runner.invoke(main, [*command, "--help"])
    assert result.exit_code == 0, result.output
    assert "Example:" in result.output
    assert "arcstudy " in result.output.split("Example:")[1]


def test_validate_paper_and_example_configs(runner):
    assert {p.name for p in PAPER_CONFIGS} >= {"fig08-stability.yaml", "fig09-stability.yaml"}
    result = runner.invoke(main, ["validate", *map(str, PAPER_CONFIGS + EXAMPLE_CONFIGS)])
    assert result.exit_code == 0, result.output
    assert "fig08-stability (stability), 204 points (step_angle[4] x radius[51])" in result.stdout
    assert "fig09-stability (stability), 71 points (radius[71])" in result.stdout


def test_docs_config_md_is_up_to_date(runner):
    """docs/config.md is `arcstudy schema`'s output; run `make docs` after changing the models."""
    result = runner.invoke(main, ["schema"])
    assert result.exit_code == 0
    assert result.stdout == (REPO_ROOT / "docs" / "config.md").read_text(encoding="utf-8")
    for key in ("`robot.torso.mass`", "`gait.step_angle`", "`sweep.<key>.num`", "[kg]", "[rad]"):
        assert key in result.stdout


def test_schema_to_file(runner, tmp_path):
    result = runner.invoke(main, ["schema", "-o", str(tmp_path / "config.md")])
    assert result.exit_code == 0
    assert (tmp_path / "config.md").read_text() == schema_markdown()


def test_sweep_exit_status_and_summary(runner, tmp_path, fake_studies):
    clean = tmp_path / "clean.yaml"
    clean.write_text("study: fake_clean\nsweep: {radius: [0.1, 0.2, 0.3]}\n")
    failing = tmp_path / "failing.yaml"
    failing.write_text("study: fake\nsweep: {radius: [0.2, 0.3, 0.9]}\n")
    out = tmp_path / "out"

    ok = runner.invoke(main, ["sweep", str(clean), "--out", str(out), "--quiet"])
    assert ok.exit_code == 0, ok.output
    assert ok.stdout.startswith("clean: 3 points, 0 failed, ")
    assert ok.stdout.rstrip().endswith(str(out / "clean" / "clean.parquet"))

    some_failed = runner.invoke(main, ["sweep", str(clean), str(failing), "--out", str(out), "-q"])
    assert some_failed.exit_code == 3, some_failed.output  # the fake study raises at radius 0.3: a bug
    assert "failing: 3 points, 2 failed (error: 1, impact_inadmissible: 1)" in some_failed.stdout
    assert "Traceback" not in some_failed.output


def test_info(runner, tmp_path, fake_studies):
    path = tmp_path / "cfg.yaml"
    path.write_text("study: fake\nsweep: {radius: [0.2, 0.3]}\n")
    runner.invoke(main, ["sweep", str(path), "--out", str(tmp_path), "-q"])
    result = runner.invoke(main, ["info", str(tmp_path / "cfg")])
    assert result.exit_code == 0, result.output
    for expected in ("name:        cfg", "study:       fake", "reproduces:  no paper figure", "points:      2 (ok: 1, error: 1)",
                     "failed:      1 (error: 1)", "config hash:", "commit:", "numpy", 'solver:      {"nodes": 7}'):
        assert expected in result.stdout
    as_json = runner.invoke(main, ["info", str(tmp_path / "cfg"), "--json"])
    assert json.loads(as_json.stdout)["points"] == 2

    missing = runner.invoke(main, ["info", str(tmp_path / "nothing")])
    assert missing.exit_code == 2
    assert missing.stderr.startswith(f"error: {tmp_path / 'nothing'}: no manifest.json")


def test_scheduler_needs_dask_backend(runner, tmp_path):
    path = tmp_path / "cfg.yaml"
    path.write_text("study: stability\n")
    result = runner.invoke(main, ["sweep", str(path), "--out", str(tmp_path / "out"), "--backend", "loky",
                                  "--scheduler", "tcp://localhost:1"])
    assert result.exit_code == 2
    assert "--scheduler needs --backend dask" in result.stderr


STABILITY_COLUMNS = {"point", "radius", "step_angle", "torso_angle", "delta_ss", "delta_sigma", "delta2", "V",
                     "xi_c", "case", "xi_min", "status", "error"}


@pytest.mark.slow
def test_real_stability_sweep_and_report(runner, tmp_path):
    """The real physics end to end: 3 radii through `arcstudy sweep`, then `arcstudy report`."""
    path = tmp_path / "small-stability.yaml"
    path.write_text("study: stability\ngait: {step_angle: 0.24, torso_angle: -0.018}\n"
                    "sweep:\n  radius: [0.0, 0.5, 1.0]\n")
    out = tmp_path / "out"
    result = runner.invoke(main, ["sweep", str(path), "--out", str(out), "--quiet"])
    assert result.exit_code in (0, 1), result.output
    table = pd.read_parquet(out / "small-stability" / "stability.parquet")
    assert STABILITY_COLUMNS <= set(table.columns)
    assert list(table["radius"]) == [0.0, 0.5, 1.0]
    assert (table["step_angle"] == 0.24).all()
    assert (table["error"] == "").all(), table["error"].tolist()  # no point raised
    assert table.loc[table["radius"] == 0.5, "status"].item() == "ok"
    manifest = json.loads((out / "small-stability" / "manifest.json").read_text())
    assert manifest["tables"] == {"stability": "stability.parquet"}
    assert manifest["solver"]  # the study's SOLVER_SETTINGS

    parallel = runner.invoke(main, ["sweep", str(path), "--out", str(tmp_path / "parallel"), "-q", "--workers", "2"])
    assert parallel.exit_code == result.exit_code, parallel.output
    pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "parallel" / "small-stability" / "stability.parquet"),
                                  table)  # same numbers whatever the workers

    html = tmp_path / "report" / "index.html"
    reported = runner.invoke(main, ["report", str(out / "small-stability"), "--html", str(html)])
    assert reported.exit_code == 0, reported.output
    assert html.exists() and html.stat().st_size > 0
