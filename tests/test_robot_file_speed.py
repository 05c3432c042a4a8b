"""Every study calibrates the robot as its robot file says (issue 18, build item 6).

``robots/heavy-torso.yaml`` states no speed, so each study that calibrates gets ``calibrate_speed:
paper`` from composition (D194) and must walk the paper robot's speed on its cycle. Checked two
ways: the composed config of every report config (physics-free), and the rows of the studies
themselves, whose torso angle must be the one an independent speed calibration finds and whose
cycle must walk at that speed (measured by ``analysis.speed.cycle_speed``, not by the study).
The rough-ground studies' walks on level ground are checked in ``tests/test_never_hang.py``.
"""

from __future__ import annotations

import pytest

from arcstudy.analysis.speed import calibrate_torso_for_speed, cycle_speed, paper_speed
from arcstudy.declare import as_rows
from arcstudy.studies.common import prepare
from arcstudy.sweep.compose import load_composed
from arcstudy.sweep.config import expand
from conftest import REPO_ROOT

HEAVY = REPO_ROOT / "robots" / "heavy-torso.yaml"
CONFIGS = sorted([*(REPO_ROOT / "configs" / "paper").glob("*.yaml"),
                  *(REPO_ROOT / "configs" / "beyond-paper").glob("*.yaml")])


@pytest.mark.parametrize("path", CONFIGS, ids=[p.stem for p in CONFIGS])
def test_every_calibrating_report_config_takes_the_robot_files_speed(path):
    config = load_composed(path, robot_file=HEAVY)
    fields = config.spec.options_model.model_fields if config.spec.options_model is not None else {}
    if "calibrate_speed" not in fields:
        return  # a study that does not calibrate (stability, optimize, passive)
    if getattr(config.options, "calibrate_xi", "calibrates") is None:
        assert config.options.calibrate_speed is None, path.name  # the config keeps its torso angle
    else:
        assert config.options.calibrate_speed == "paper", path.name
        assert config.origin["robot"]["calibrate_speed"] is None  # the file states none: the paper's


def _heavy(radius: float):
    point = expand(load_composed(REPO_ROOT / "configs/paper/fig12-energy.yaml", robot_file=HEAVY))[0]
    assert point.robot.torso_mass == 22.0  # the file's robot
    return point.robot.replace(radius=radius), point.gait


@pytest.mark.parametrize("kind", ["profile", "energy", "com", "basin", "simulation"])
def test_each_calibrated_study_walks_the_robot_files_speed(kind):
    import importlib

    study = importlib.import_module(f"arcstudy.studies.{kind}")
    point = importlib.import_module(f"arcstudy.studies.{kind}.point")
    cheap = {"basin": {"check": False, "grid": 2, "max_steps": 5}, "simulation": {"steps": 1, "sample_rate": 0.0}}
    options = study.SPEC.options_model(calibrate_speed="paper", **cheap.get(kind, {}))
    robot, gait = _heavy(0.3)
    speed = paper_speed()
    torso = calibrate_torso_for_speed(robot, gait, speed)
    g = prepare(robot, gait.replace(torso_angle=torso))
    assert cycle_speed(g.biped, g.path, g.map) == pytest.approx(speed, rel=1e-6)  # the independent route
    tables = point.run_point(robot, gait, options)
    row = as_rows(tables[study.SPEC.table])[0]  # rows or columns
    assert row["status"] == "ok", row.get("reason")
    assert row["torso_angle"] == pytest.approx(torso, abs=1e-9), kind
