"""Config composition: robot files (`robot: {from: ...}`, `--robot`) and `--set` overrides."""

from __future__ import annotations

import json
import os

import pandas as pd
import pytest
from click.testing import CliRunner
from conftest import REPO_ROOT

from arcstudy.cli import main
from arcstudy.sweep.compose import load_composed, read_robot_file
from arcstudy.sweep.config import ConfigError, config_hash
from arcstudy.sweep.compose import load_config

STABILITY = "study: stability\ngait: {step_angle: 0.24, torso_angle: -0.018}\nsweep: {radius: [0.3, 0.5]}\n"


@pytest.fixture
def runner() -> CliRunner:
    return CliRunner()


@pytest.mark.parametrize("override, key", [
    ("robot.torso.mass=abc", "robot.torso.mass"),   # a value of the wrong type
    ("robot.nose=1", "robot.nose"),                  # a key the robot does not have
    ("radius", "radius"),                            # no value at all
])
def test_bad_set_exits_2_naming_the_key(runner, tmp_path, override, key):
    path = tmp_path / "c.yaml"
    path.write_text(STABILITY)
    result = runner.invoke(main, ["sweep", str(path), "--out", str(tmp_path / "out"), "-q", "--set", override])
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output
    error = result.stderr
    assert error.startswith("error: ") and key in error, error
    assert "--set" in error
    assert not (tmp_path / "out").exists()  # nothing ran


def test_set_reaches_into_an_optional_section():
    """``optimize.require`` is optional (``RequireOptions | None``): --set reaches its keys, and a
    typo in one is named with the section's keys, not refused as a value."""
    from arcstudy.sweep.compose import check_override_key

    check_override_key("optimize.require.max_iterations", "optimize")
    with pytest.raises(ConfigError, match=r"unknown key 'max_iterationz' in optimize.require \(did you mean "
                                          r"'max_iterations'\?\)"):
        check_override_key("optimize.require.max_iterationz", "optimize")
    with pytest.raises(ConfigError, match="is a value, not a section"):
        check_override_key("optimize.friction.x", "optimize")


def test_set_and_file_give_the_same_hash_and_tables(runner, tmp_path):
    """An override is part of the resolved config: same hash, same provenance config, same table."""
    in_file = tmp_path / "in-file" / "c.yaml"
    in_file.parent.mkdir()
    in_file.write_text(STABILITY.replace("gait:", "robot: {torso: {mass: 20.0}}\ngait:").replace("0.24", "0.2"))
    by_set = tmp_path / "by-set" / "c.yaml"
    by_set.parent.mkdir()
    by_set.write_text(STABILITY)
    overrides = ["robot.torso.mass=20", "gait.step_angle=0.2"]
    assert config_hash(load_config(in_file)) == config_hash(load_composed(by_set, overrides=overrides))
    assert config_hash(load_config(by_set)) != config_hash(load_composed(by_set, overrides=overrides))

    tables = []
    for path, extra in ((in_file, []), (by_set, [a for o in overrides for a in ("--set", o)])):
        out = path.parent / "out"
        result = runner.invoke(main, ["sweep", str(path), "--out", str(out), "-q", *extra])
        assert result.exit_code in (0, 1), result.output
        manifest = json.loads((out / "c" / "manifest.json").read_text())
        tables.append((pd.read_parquet(out / "c" / "stability.parquet"), manifest))
    (a, ma), (b, mb) = tables
    pd.testing.assert_frame_equal(a, b)
    assert ma["config_hash"] == mb["config_hash"] and ma["config"] == mb["config"]
    assert mb["composed_from"]["overrides"] == overrides  # recorded, outside the hash
    assert b["step_angle"].eq(0.2).all()

    # The refuse-a-different-config check sees overrides: the same folder with another value is refused.
    out = by_set.parent / "out"
    refused = runner.invoke(main, ["sweep", str(by_set), "--out", str(out), "-q", "--set", "robot.torso.mass=21"])
    assert refused.exit_code == 2, refused.output


def test_robot_from_file_resolves_against_the_config_and_keys_beside_it_win(tmp_path):
    robots = tmp_path / "robots"
    robots.mkdir()
    (robots / "mine.yaml").write_text("leg_length: 0.9\ntorso: {mass: 30.0, com: 0.2}\ncalibrate_speed: 0.4\n")
    configs = tmp_path / "configs"
    configs.mkdir()
    path = configs / "energy.yaml"
    path.write_text("study: energy\nrobot: {from: ../robots/mine.yaml, torso: {mass: 25.0}}\n"
                    "sweep: {radius: [0.2]}\n")
    config = load_config(path)
    assert config.robot.leg_length == 0.9
    assert (config.robot.torso.mass, config.robot.torso.com) == (25.0, 0.2)  # beside `from` wins, per key
    assert config.options.calibrate_speed == 0.4  # the robot's speed goes to the calibrated study
    assert config.origin["robot"]["name"] == "mine"

    written = configs / "written.yaml"
    written.write_text("study: energy\nrobot: {leg_length: 0.9, torso: {mass: 25.0, com: 0.2}}\n"
                       "energy: {calibrate_speed: 0.4}\nsweep: {radius: [0.2]}\nname: energy\n")
    assert config_hash(load_config(written)) == config_hash(config)


def test_robot_option_replaces_the_robot_and_keeps_an_explicit_null_calibration(tmp_path):
    robot = tmp_path / "r.yaml"
    robot.write_text("torso: {mass: 18.0}\ncalibrate_speed: 0.35\n")
    config = load_composed(REPO_ROOT / "configs" / "paper" / "fig12-energy.yaml", robot_file=robot)
    assert config.robot.torso.mass == 18.0 and config.options.calibrate_speed == 0.35
    fixed = tmp_path / "fixed.yaml"
    fixed.write_text("study: energy\nenergy: {calibrate_xi: null}\n")
    assert load_composed(fixed, robot_file=robot).options.calibrate_speed is None  # keeps the fixed torso
    com = load_composed(REPO_ROOT / "configs" / "paper" / "fig05-06-com.yaml", robot_file=robot)
    assert com.options.xi is None  # impact velocities at the robot's own cycle, not at the paper's xi = 16.27
    stability = load_composed(REPO_ROOT / "configs" / "paper" / "fig08-stability.yaml", robot_file=robot)
    assert stability.robot.torso.mass == 18.0  # a study without calibration just takes the robot


def test_robot_file_errors_name_the_robot_file_and_key(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("torso: {mass: -1}\nnose: 2\ncalibrate_speed: fast\n")
    with pytest.raises(ConfigError) as caught:
        read_robot_file(bad)
    assert caught.value.file == str(bad) and caught.value.key == "calibrate_speed"
    bad.write_text("torso: {mass: -1}\nnose: 2\n")
    with pytest.raises(ConfigError) as caught:
        read_robot_file(bad)
    assert {key for key, _ in caught.value.errors} == {"torso.mass", "nose"}
    config = tmp_path / "c.yaml"
    config.write_text("study: stability\nrobot: {from: missing.yaml}\n")
    with pytest.raises(ConfigError) as caught:
        load_config(config)
    assert str(tmp_path / "missing.yaml") in str(caught.value) and "no such file" in str(caught.value)


@pytest.mark.parametrize("robot", sorted((REPO_ROOT / "robots").glob("*.yaml")), ids=lambda p: p.stem)
def test_shipped_robot_files_are_valid_and_every_value_explained(robot):
    values, speed = read_robot_file(robot)
    assert speed is None or speed > 0
    for line in robot.read_text().splitlines():
        stripped = line.split("#")[0].strip()
        if ":" in stripped and not stripped.endswith(":"):
            assert "#" in line, f"{robot.name}: no comment on {line!r}"


def test_paper_robot_file_is_the_default_robot():
    """robots/paper.yaml states exactly the defaults every config takes (no silent divergence)."""
    from arcstudy.sweep.config import RobotConfig

    values, _ = read_robot_file(REPO_ROOT / "robots" / "paper.yaml")
    assert RobotConfig.model_validate(values) == RobotConfig()


@pytest.mark.slow
def test_robot_file_without_speed_calibrates_to_the_paper_robots_speed(tmp_path):
    from arcstudy.analysis.speed import paper_speed
    from arcstudy.report.robots import report_robot
    from arcstudy.studies.energy.point import run_point

    robot = tmp_path / "plain.yaml"
    robot.write_text("torso: {mass: 17.0}\n")
    config = load_composed(REPO_ROOT / "configs" / "paper" / "fig12-energy.yaml", robot_file=robot)
    # composed without physics: the study resolves `paper` to the paper robot's speed (D194)
    assert config.options.calibrate_speed == "paper"
    assert config.origin["robot"] == {"name": "plain", "file": str(robot), "calibrate_speed": None,
                                      "speed_source": "paper robot"}
    robot_params, gait = config.robot.to_params().replace(radius=0.3), config.gait.to_params()
    by_symbol = run_point(robot_params, gait, config.options)["energy"][0]
    by_number = run_point(robot_params, gait, config.options.model_copy(
        update={"calibrate_speed": paper_speed()}))["energy"][0]
    assert by_symbol == by_number and by_symbol["status"] == "ok"
    manifest = {"study": config.study, "config": {"robot": config.robot.model_dump()}, "composed_from": config.origin}
    note = report_robot([manifest]).note()  # the report says where the speed came from
    assert "the paper robot's speed on its calibrated cycle" in note and "states none" in note


def test_robot_file_actuators_reach_the_energy_studies(tmp_path):
    """A robot file's ``actuators:`` go to the study's section; a bad value names the file and key."""
    robot = tmp_path / "r.yaml"
    robot.write_text("torso: {mass: 18.0}\nactuators:\n  knee: {torque_constant: 0.05, resistance: 1.0, "
                     "efficiency: 0.9, lead: 0.005}\n  regeneration: 0.5\n")
    config = load_composed(REPO_ROOT / "configs" / "beyond-paper" / "radius-choice-paper.yaml", robot_file=robot)
    assert config.options.actuators.knee.lead == 0.005 and config.options.actuators.regeneration == 0.5
    assert config.options.actuators.hip.gear_ratio == 100.0  # the hip keeps its default
    stability = load_composed(REPO_ROOT / "configs" / "paper" / "fig08-stability.yaml", robot_file=robot)
    assert stability.robot.torso.mass == 18.0  # a study without the option just takes the robot
    robot.write_text("actuators:\n  knee: {torque_constant: 0.05, resistance: 1.0, efficiency: 1.5, lead: 0.005}\n")
    with pytest.raises(ConfigError) as caught:
        read_robot_file(robot)
    assert caught.value.file == str(robot) and caught.value.key == "actuators.knee.efficiency"


def test_paper_robot_file_states_the_actuator_defaults():
    """robots/paper.yaml's commented actuators: section, uncommented, is exactly the code's defaults."""
    import yaml

    from arcstudy.studies.options import ActuatorOptions

    lines = (REPO_ROOT / "robots" / "paper.yaml").read_text().splitlines()
    start = lines.index("# actuators:")
    block = "\n".join(line[2:] for line in lines[start:] if line.startswith("# "))
    assert ActuatorOptions.model_validate(yaml.safe_load(block)["actuators"]) == ActuatorOptions()


@pytest.mark.slow
def test_a_config_is_composed_without_physics():
    """Composing a config with a robot file that states no speed loads no physics module: the
    speed target is resolved by the study that calibrates (issue 18)."""
    import subprocess
    import sys

    code = ("import sys; from arcstudy.sweep.compose import load_composed; "
            "c = load_composed('configs/paper/fig12-energy.yaml', robot_file='robots/heavy-torso.yaml'); "
            "print(c.options.calibrate_speed); "
            "print(sorted(m for m in sys.modules if m.startswith(('arcstudy.analysis', 'arcstudy.sim', "
            "'arcstudy.control', 'arcstudy.model.biped', 'scipy'))))")
    out = subprocess.run([sys.executable, "-c", code], cwd=REPO_ROOT, capture_output=True, text=True, check=True,
                         env={**os.environ, "PYTHONPATH": str(REPO_ROOT)})
    assert out.stdout.split("\n")[:2] == ["paper", "[]"], out.stdout + out.stderr
