"""Configs: every bad config is an error naming the file and the key path, through the library and
through the CLI (exit 2, no traceback, nothing written); good configs expand as documented."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from click.testing import CliRunner

from arcstudy.cli import main
from arcstudy.model.params import GaitParams, RobotParams
from arcstudy.sweep import ConfigError, config_hash, expand, load_config, parse_config, resolved_config

GOOD = "study: stability\n"

#: (id, YAML text or None for a missing file, expected key path, a word of the expected message)
BAD_CONFIGS = [
    ("missing-file", None, "", "no such file"),
    ("empty-file", "", "", "empty config"),
    ("malformed-yaml", "study: stability\nrobot: {radius: 0.5\n", "line 3, column 1", "malformed YAML"),
    ("duplicate-key", "study: stability\nsweep:\n  radius: [0.1]\n  radius: [0.2]\n", "line 4, column 3", "duplicate key"),
    ("top-level-list", "- study: stability\n", "(top level)", "mapping"),
    ("no-study", "robot: {radius: 0.5}\n", "study", "required"),
    ("unknown-study", "study: stabilty\n", "study", "unknown study 'stabilty'"),
    ("unknown-top-key", GOOD + "sweeps: {radius: [0.1]}\n", "sweeps", "unknown key 'sweeps'"),
    ("unknown-nested-key", GOOD + "robot:\n  torso: {mass: 15.0, intertia: 0.3}\n", "robot.torso.intertia", "did you mean 'inertia'"),
    ("options-of-other-study", GOOD + "fake: {scale: 2.0}\n", "fake", "unknown key"),
    ("wrong-type-string", GOOD + "robot: {radius: big}\n", "robot.radius", "valid number"),
    ("wrong-type-quoted-number", GOOD + "robot: {radius: '0.5'}\n", "robot.radius", "valid number"),
    ("wrong-type-bool", GOOD + "gait: {step_angle: yes}\n", "gait.step_angle", "valid number"),
    ("section-not-mapping", GOOD + "robot: 0.5\n", "robot", "dictionary"),
    ("negative-mass", GOOD + "robot:\n  torso: {mass: -15.0}\n", "robot.torso.mass", "greater than 0"),
    ("negative-inertia", GOOD + "robot:\n  shank: {inertia: -0.05}\n", "robot.shank.inertia", "greater than or equal to 0"),
    ("negative-length", GOOD + "robot: {leg_length: -0.8}\n", "robot.leg_length", "greater than 0"),
    ("negative-radius", GOOD + "robot: {radius: -0.1}\n", "robot.radius", "greater than or equal to 0"),
    ("nan", GOOD + "gait: {torso_angle: .nan}\n", "gait.torso_angle", "finite"),
    ("short-slopes", GOOD + "gait: {final_slopes: [1.0, 2.0, 3.0]}\n", "gait.final_slopes", "expected 4"),
    ("bad-name", GOOD + "name: ../elsewhere\n", "name", "pattern"),
    ("range-num-zero", GOOD + "sweep:\n  radius: {start: 0.0, stop: 1.0, num: 0}\n", "sweep.radius.num", "greater than or equal to 1"),
    ("range-reversed", GOOD + "sweep:\n  radius: {start: 1.0, stop: 0.0, num: 5}\n", "sweep.radius", "reversed"),
    ("range-empty", GOOD + "sweep:\n  radius: {start: 0.5, stop: 0.5, num: 5}\n", "sweep.radius", "empty range"),
    ("range-unknown-field", GOOD + "sweep:\n  radius: {start: 0.0, stop: 1.0, num: 3, step: 0.5}\n", "sweep.radius.step", "unknown key"),
    ("range-missing-num", GOOD + "sweep:\n  radius: {start: 0.0, stop: 1.0}\n", "sweep.radius.num", "required"),
    ("empty-list", GOOD + "sweep:\n  step_angle: []\n", "sweep.step_angle", "empty list"),
    ("scalar-sweep", GOOD + "sweep:\n  radius: 0.5\n", "sweep.radius", "list of values"),
    ("non-number-in-list", GOOD + "sweep:\n  radius: [0.1, wide]\n", "sweep.radius[1]", "finite number"),
    ("unknown-sweep-key", GOOD + "sweep:\n  mass: [10.0, 20.0]\n", "sweep.mass", "did you mean 'torso.mass'"),
    ("unknown-dotted-sweep-key", GOOD + "sweep:\n  torso.length: [1.0]\n", "sweep.torso.length", "unknown sweep key"),
    ("sweep-value-out-of-range", GOOD + "sweep:\n  radius: [0.2, -0.1, 0.5]\n", "sweep.radius[1]", "robot.radius"),
    ("sweep-range-out-of-range", GOOD + "sweep:\n  torso.mass: {start: -1.0, stop: 1.0, num: 3}\n", "sweep.torso.mass[0]", "robot.torso.mass"),
    ("sweep-twice", GOOD + "sweep:\n  radius: [0.1]\n  robot.radius: [0.2]\n", "sweep.robot.radius", "twice"),
    # the paper figures a config reproduces (which the report draws for its folder) are data, checked
    ("reproduces-typo", GOOD + "reproduces: [fig08, fig9]\n", "reproduces[1]", "(did you mean 'fig09'?)"),
    ("reproduces-other-study", GOOD + "reproduces: fig05\n", "reproduces[0]", "fig05 is reproduced by study com"),
    ("reproduces-unknown", GOOD + "reproduces: [fig13]\n", "reproduces[0]", "expected one of: fig08, fig09, table01"),
    ("reproduces-twice", GOOD + "reproduces: [fig08, fig08]\n", "reproduces[1]", "listed twice"),
    ("reproduces-not-a-list", GOOD + "reproduces: {fig: 8}\n", "reproduces", "expected a list of the paper's figures"),
]


def _write(tmp_path: Path, text: str | None) -> Path:
    path = tmp_path / "bad-config.yaml"
    if text is not None:
        path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.parametrize("text, key, words", [case[1:] for case in BAD_CONFIGS], ids=[case[0] for case in BAD_CONFIGS])
def test_bad_config_names_file_and_key(tmp_path, fake_studies, text, key, words):
    path = _write(tmp_path, text)
    with pytest.raises(ConfigError) as caught:
        load_config(path)
    error = caught.value
    assert error.file == str(path)
    assert error.key == key
    assert words in error.message
    assert str(error).startswith(f"{path}: {key + ': ' if key else ''}")


@pytest.mark.parametrize("command", ["sweep", "validate"])
@pytest.mark.parametrize("text, key, words", [case[1:] for case in BAD_CONFIGS], ids=[case[0] for case in BAD_CONFIGS])
def test_bad_config_through_cli(tmp_path, fake_studies, command, text, key, words):
    path = _write(tmp_path, text)
    out = tmp_path / "out"
    args = [command, str(path)] + (["--out", str(out), "--quiet"] if command == "sweep" else [])
    result = CliRunner().invoke(main, args)
    assert result.exit_code == 2, result.output
    assert result.stderr.startswith(f"error: {path}: {key}")
    assert words in result.stderr
    assert "Traceback" not in result.output
    assert not out.exists()


def test_one_bad_config_stops_all(tmp_path, fake_studies):
    good = tmp_path / "good.yaml"
    good.write_text("study: fake_clean\n")
    bad = _write(tmp_path, GOOD + "robot: {radius: -1.0}\n")
    result = CliRunner().invoke(main, ["sweep", str(good), str(bad), "--out", str(tmp_path / "out")])
    assert result.exit_code == 2
    assert "robot.radius" in result.stderr
    assert not (tmp_path / "out").exists()


def test_two_configs_with_one_name_refused(tmp_path):
    for stem in ("a", "b"):
        (tmp_path / f"{stem}.yaml").write_text("name: same\nstudy: stability\n")
    result = CliRunner().invoke(main, ["validate", str(tmp_path / "a.yaml"), str(tmp_path / "b.yaml")])
    assert result.exit_code == 2
    assert "same folder" in result.stderr


# --- good configs -----------------------------------------------------------------------------------

def test_defaults_are_the_parameter_defaults(tmp_path):
    path = tmp_path / "just-study.yaml"
    path.write_text(GOOD)
    config = load_config(path)
    assert config.name == "just-study"
    points = expand(config)
    assert len(points) == 1
    assert points[0].index == 0 and points[0].coords == {}
    assert points[0].robot == RobotParams()
    assert points[0].gait == GaitParams()
    assert math.isinf(points[0].gait.friction)


def test_full_config_sets_every_parameter(tmp_path):
    path = tmp_path / "full.yaml"
    path.write_text(
        "name: custom\nstudy: stability\n"
        "robot:\n  leg_length: 0.85\n  radius: 0.3\n  gravity: 9.8\n"
        "  torso: {mass: 12.0, inertia: 0.25, com: 0.15}\n"
        "  thigh: {mass: 1.5, inertia: 0.02, com: 0.25}\n"
        "  shank: {mass: 0.8, inertia: 0.04, com: 0.35}\n"
        "gait:\n  step_angle: 0.3\n  torso_angle: -0.05\n  final_slopes: [-2.0, 1e-5, 0.2, -0.5]\n"
        "  stance_extension: 0.02\n  swing_retraction: 0.03\n  torso_mid_ratio: 1.2\n  friction: 0.9\n"
    )
    point = expand(load_config(path))[0]
    assert point.robot == RobotParams(radius=0.3, leg_length=0.85, torso_mass=12.0, torso_inertia=0.25,
                                      torso_com=0.15, thigh_mass=1.5, thigh_inertia=0.02, thigh_com=0.25,
                                      shank_mass=0.8, shank_inertia=0.04, shank_com=0.35, gravity=9.8)
    # 1e-5 is a float (PyYAML alone reads it as a string).
    assert point.gait == GaitParams(step_angle=0.3, torso_angle=-0.05, final_slopes=(-2.0, 1e-5, 0.2, -0.5),
                                    stance_extension=0.02, swing_retraction=0.03, torso_mid_ratio=1.2, friction=0.9)


def test_sweep_order_and_size():
    config = parse_config({"study": "stability", "sweep": {
        "radius": {"start": 0.0, "stop": 1.0, "num": 3},
        "step_angle": [0.04, 0.12],
    }})
    points = expand(config)
    assert config.num_points == len(points) == 6
    assert [p.index for p in points] == list(range(6))
    # Keys in the order written, the last key fastest.
    assert [(p.coords["radius"], p.coords["step_angle"]) for p in points] == [
        (0.0, 0.04), (0.0, 0.12), (0.5, 0.04), (0.5, 0.12), (1.0, 0.04), (1.0, 0.12)]
    assert all(p.robot.radius == p.coords["radius"] and p.gait.step_angle == p.coords["step_angle"] for p in points)
    assert list(points[0].coords) == ["radius", "step_angle"]


def test_dotted_and_prefixed_sweep_keys():
    config = parse_config({"study": "stability", "robot": {"torso": {"mass": 20.0}}, "sweep": {
        "torso.mass": [10.0, 12.0],
        "robot.shank.com": [0.3],
        "gait.friction": [0.5],
    }})
    assert list(config.sweep) == ["torso.mass", "shank.com", "friction"]
    points = expand(config)
    assert [p.robot.torso_mass for p in points] == [10.0, 12.0]
    assert all(p.robot.shank_com == 0.3 and p.gait.friction == 0.5 for p in points)
    assert all(p.robot.torso_inertia == RobotParams().torso_inertia for p in points)
    assert config.robot.torso.mass == 20.0  # the base config is untouched


def test_hash_is_of_the_resolved_config():
    listed = parse_config({"study": "stability", "sweep": {"radius": [0.0, 0.5, 1.0]}}, default_name="x")
    ranged = parse_config({"study": "stability", "sweep": {"radius": {"start": 0.0, "stop": 1.0, "num": 3}}},
                          default_name="x")
    defaults_written = parse_config({"study": "stability", "robot": {"radius": 0.5, "torso": {"mass": 15.0}},
                                     "sweep": {"radius": [0.0, 0.5, 1.0]}, "run": {"workers": 3}}, default_name="x")
    assert config_hash(listed) == config_hash(ranged) == config_hash(defaults_written)
    swapped = parse_config({"study": "stability", "sweep": {"step_angle": [0.1, 0.2], "radius": [0.0]}},
                           default_name="x")
    ordered = parse_config({"study": "stability", "sweep": {"radius": [0.0], "step_angle": [0.1, 0.2]}},
                           default_name="x")
    assert config_hash(swapped) != config_hash(ordered)  # the point order differs
    changed = parse_config({"study": "stability", "gait": {"torso_angle": -0.02},
                            "sweep": {"radius": [0.0, 0.5, 1.0]}}, default_name="x")
    assert config_hash(changed) != config_hash(listed)


def test_resolved_config_round_trips():
    config = parse_config({"study": "stability", "gait": {"friction": 0.7},
                           "sweep": {"radius": {"start": 0.0, "stop": 1.0, "num": 5}}}, default_name="rt")
    resolved = resolved_config(config)
    again = parse_config(json.loads(json.dumps(resolved)))
    assert config_hash(again) == config_hash(config)
    assert resolved == json.loads(json.dumps(resolved))


def test_study_options_section(fake_studies):
    config = parse_config({"study": "fake", "fake": {"scale": 2.0}}, default_name="opt")
    assert config.options.scale == 2.0
    assert resolved_config(config)["fake"] == {"scale": 2.0}
    assert parse_config({"study": "fake"}, default_name="opt").options.scale == 1.0
    with pytest.raises(ConfigError) as caught:
        parse_config({"study": "fake", "fake": {"scael": 2.0}}, file="f.yaml", default_name="opt")
    assert caught.value.key == "fake.scael"


def _manifest(out: Path, name: str) -> dict:
    return json.loads((out / name / "manifest.json").read_text())


@pytest.mark.slow
def test_precedence_command_line_over_yaml_over_default(tmp_path, fake_studies):
    runner = CliRunner()
    default = tmp_path / "default.yaml"
    default.write_text("study: fake_clean\nsweep: {radius: [0.1, 0.2, 0.3, 0.4]}\n")
    from_yaml = tmp_path / "from-yaml.yaml"
    from_yaml.write_text("study: fake_clean\nrun: {workers: 2, batch_size: 3}\nsweep: {radius: [0.1, 0.2, 0.3, 0.4]}\n")
    out = tmp_path / "out"

    assert runner.invoke(main, ["sweep", str(default), "--out", str(out), "-q"]).exit_code == 0
    assert (_manifest(out, "default")["workers"], _manifest(out, "default")["batch_size"]) == (1, 1)

    assert runner.invoke(main, ["sweep", str(from_yaml), "--out", str(out), "-q"]).exit_code == 0
    assert (_manifest(out, "from-yaml")["workers"], _manifest(out, "from-yaml")["batch_size"]) == (2, 3)

    result = runner.invoke(main, ["sweep", str(from_yaml), "--out", str(out), "-q", "--workers", "1", "--batch-size", "4"])
    assert result.exit_code == 0, result.output
    assert (_manifest(out, "from-yaml")["workers"], _manifest(out, "from-yaml")["batch_size"]) == (1, 4)
