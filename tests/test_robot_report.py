"""The whole chain for a robot of the user's own: robot file -> paper sweeps -> report naming it."""

from __future__ import annotations

import json

import pandas as pd
import pytest
from click.testing import CliRunner
from conftest import REPO_ROOT

from arcstudy.cli import main

#: A reduced set of the paper configs (their radius sweep cut to two radii by --set) keeps it fast.
CONFIGS = ["table02-calibration", "fig08-stability", "fig07-profile"]
ROBOT = """\
leg_length: 0.85
torso: {mass: 18.5, com: 0.15}
thigh: {mass: 1.25}
calibrate_speed: 0.33
"""


@pytest.fixture(scope="module")
def robot_report(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("robot-report")
    robot = tmp / "my-biped.yaml"
    robot.write_text(ROBOT)
    out = tmp / "out" / "my-biped"
    runner = CliRunner()
    configs = [str(REPO_ROOT / "configs" / "paper" / f"{name}.yaml") for name in CONFIGS]
    swept = runner.invoke(main, ["sweep", *configs, "--robot", str(robot), "--out", str(out), "-q",
                                 "--set", "sweep.radius=[0.2, 0.4]"])
    assert swept.exit_code in (0, 1), swept.output
    html = tmp / "my-biped.html"
    built = runner.invoke(main, ["report", *(str(out / name) for name in CONFIGS), "--html", str(html)])
    assert built.exit_code == 0, built.output
    return out, html.read_text(encoding="utf-8")


@pytest.mark.slow
def test_tables_and_provenance_carry_the_robots_parameters(robot_report):
    out, _ = robot_report
    for name in CONFIGS:
        manifest = json.loads((out / name / "manifest.json").read_text())
        robot = manifest["config"]["robot"]
        assert (robot["leg_length"], robot["torso"]["mass"], robot["torso"]["com"], robot["thigh"]["mass"]) == \
            (0.85, 18.5, 0.15, 1.25)
        assert robot["shank"]["mass"] == 1.0  # not in the file: the default
        assert manifest["composed_from"]["robot"]["name"] == "my-biped"
        for table in manifest["tables"].values():
            frame = pd.read_parquet(out / name / table)
            if "leg_length" in frame:
                assert frame["leg_length"].eq(0.85).all(), name
    calibration = pd.read_parquet(out / "table02-calibration" / "calibration.parquet")
    ok = calibration[calibration["status"] == "ok"]
    assert len(ok) == 2 and ok["speed_target"].eq(0.33).all()
    assert ok["speed"].sub(0.33).abs().max() < 1e-6  # calibrated to the robot file's speed, not xi_c


@pytest.mark.slow
def test_report_names_the_robot_and_marks_paper_only_claims(robot_report):
    _, html = robot_report
    assert "<title>arcstudy report: robot my-biped</title>" in html
    assert "walks at 0.33 m/s, stated by the robot file" in html
    assert "paper&#39;s robot only" in html or "paper's robot only" in html
    header = html.split("<header>")[1].split("</header>")[0]  # the robot's Table 1 in the page's header
    assert "whole robot (M)" in header and "<td>18.5</td>" in header and "<td>23</td>" in header  # 18.5 + 2 (1.25 + 1)
    assert "paper&#39;s torso angle" not in html  # Table 2 is not compared with the paper's robot
    assert 'class="error"' not in html  # every figure and caption rendered
    assert html.count("<svg") >= 2  # Figs 8 and 7 are drawn


def test_an_extra_study_of_another_robot_does_not_make_the_report_another_robots():
    """The paper's report holds the radius-choice study of the heavy-torso robot beside the paper's
    figures: the report stays the paper robot's, and its paper-only claims stay graded."""
    from arcstudy.report.robots import report_robot

    paper = {"name": "fig08-stability", "study": "stability",
             "config": {"robot": {"torso": {"mass": 15.0}}, "reproduces": ["fig08"]}}
    extra = {"name": "radius-choice-heavy-torso", "study": "optimize", "config": {"robot": {"torso": {"mass": 25.0}}}}
    assert report_robot([paper, extra]).is_paper
    assert not report_robot([{**paper, "config": extra["config"]}, extra]).is_paper
    assert not report_robot([extra]).is_paper  # no paper figure: every directory decides


def test_every_declared_robot_parameter_but_the_radius_tells_another_robot_apart():
    """The report's robot views come from the declarations (``model.params.ROBOT``): a robot that
    differs from Table 1's in any one parameter is not called the paper's, and Table 1's finding names
    that parameter with both values; the foot radius, which the studies sweep, changes neither."""
    from arcstudy.model.params import ROBOT, RobotParams
    from arcstudy.report.figures.robot import table01_finding, table01_parameters
    from arcstudy.report.robots import is_paper_robot

    default = RobotParams()
    for param in ROBOT:
        value = 1.5 * getattr(default, param.attr) + 0.1
        section: dict = {}
        *path, last = param.key.split(".")
        inner = section
        for part in path:
            inner = inner.setdefault(part, {})
        inner[last] = value
        manifest = {"name": "x", "study": "stability", "config": {"robot": section}}
        finding = table01_finding({}, manifest)
        if param.attr == "radius":
            assert is_paper_robot(manifest) and "Changed" not in finding
            continue
        assert not is_paper_robot(manifest), param.key
        assert f"{param.attr.replace('_', ' ')} = {value:.3g} (paper {getattr(default, param.attr):.3g})" in finding, finding
        shown = table01_parameters({}, manifest).to_numpy().ravel()
        assert any(f"{value:.3g}" in cell if isinstance(cell, str) else abs(float(cell) - value) < 1e-12
                   for cell in shown), (param.key, shown)
