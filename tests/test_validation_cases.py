"""Issue 19's validation and determinism cases (6-10, 12), each reproduced as a user meets it.

Each case was found by running the CLI as a careful user would; each test here runs that input
again and asserts what a user should read: exit status 2 and a one-line error naming the file
and the key path (or a warning where a value is merely odd), never a traceback, and, for case
12, tables equal bit for bit whatever the number of workers or the batch size.
"""

from __future__ import annotations

import os

import numpy as np
import pandas as pd
import pytest
import yaml
from click.testing import CliRunner

from arcstudy.cli import main
from arcstudy.declare import table_of
from arcstudy.sweep.compose import load_composed
from arcstudy.sweep.config import config_hash, parse_config
from arcstudy.sweep.registry import StudySpec

TESTS_DIR = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(TESTS_DIR)
HEAVY_TORSO = os.path.join(REPO, "robots", "heavy-torso.yaml")


def write(folder, name: str, config) -> str:
    path = folder / name
    path.write_text(config if isinstance(config, str) else yaml.safe_dump(config, sort_keys=False))
    return str(path)


def validate(*args: str):
    return CliRunner().invoke(main, ["validate", *args])


def refused(result, key: str, *words: str) -> str:
    """The one error line of an exit-2 result, which names ``key``."""
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output
    lines = [line for line in result.stderr.splitlines() if line.startswith("error: ")]
    assert lines, result.stderr
    matching = [line for line in lines if f": {key}: " in line]
    assert matching, f"no error names {key!r}: {lines}"
    for word in words:
        assert word in matching[0], matching[0]
    return matching[0]


# --- case 6: an empty list of roughnesses -----------------------------------------------------------

def test_case6_an_empty_height_std_list_is_refused(tmp_path):
    path = write(tmp_path, "t.yaml", {"study": "terrain", "terrain": {"height_std": [], "runs": 2}})
    line = refused(validate(path), "terrain.height_std", "empty list")
    assert line.startswith(f"error: {path}: ")


# --- case 7: provenance cannot be forged ------------------------------------------------------------

@pytest.mark.parametrize("key", ["origin", "warnings", "options"])
def test_case7_internal_fields_cannot_be_written_in_a_config(tmp_path, key):
    path = write(tmp_path, "s.yaml", {"study": "stability", key: {"robot": {"name": "forged"}}})
    line = refused(validate(path), key, "unknown key")
    assert "origin" not in line.split("expected one of:")[-1]  # never offered as a key


def test_case7_the_origin_is_what_composition_found(tmp_path):
    path = write(tmp_path, "e.yaml", {"study": "energy", "robot": {"from": HEAVY_TORSO}})
    config = load_composed(path)
    assert config.origin["robot"]["file"] == HEAVY_TORSO
    with pytest.raises(Exception, match="unknown key 'origin'"):
        parse_config({"study": "energy", "origin": {"robot": {"file": "forged.yaml"}}})


# --- case 8: --set gait.path -----------------------------------------------------------------------

@pytest.fixture(scope="module")
def optimum(tmp_path_factory):
    """A small optimum (R = 0.5, two free groups, no friction limit) run by the CLI."""
    folder = tmp_path_factory.mktemp("optimum")
    config = write(folder, "opt.yaml", {
        "name": "opt", "study": "optimize", "robot": {"radius": 0.5},
        "optimize": {"free": ["stance_extension", "torso_angle"], "friction": None, "clearance": 0.002,
                     "delta2_max": 0.999, "starts": 1, "simulate": False},
    })
    result = CliRunner().invoke(main, ["sweep", config, "--out", str(folder / "out"), "--quiet", "--workers", "1"])
    assert result.exit_code == 0, result.output
    table = folder / "out" / "opt" / "optimize.parquet"
    row = pd.read_parquet(table).iloc[0]
    assert row["status"] == "ok"
    return folder, table, row


@pytest.mark.slow  # an optimisation (~15 s on an idle machine)
def test_case8_set_gait_path_composes_the_config_the_file_would(optimum, tmp_path, monkeypatch):
    folder, table, row = optimum
    # keys beside the path win, whichever way the path is given
    written = write(tmp_path, "w.yaml", {"name": "g", "study": "stability",
                                         "gait": {"path": {"from": str(table), "point": 0}, "step_angle": 0.3}})
    plain = write(tmp_path, "p.yaml", {"name": "g", "study": "stability", "gait": {"step_angle": 0.3}})
    expected = load_composed(written)
    monkeypatch.chdir(folder)  # a relative path on the command line is the working directory's
    for overrides in (["gait.path={from: out/opt/optimize.parquet, point: 0}"],
                      ["gait.path.from=out/opt/optimize.parquet", "gait.path.point=0"]):
        config = load_composed(plain, overrides=overrides)
        assert config_hash(config) == config_hash(expected), overrides
        assert config.gait == expected.gait and config.robot.radius == row["radius"]
        assert config.gait.step_angle == 0.3 and config.gait.torso_angle == row["torso_angle"]
        assert config.origin["gait"]["file"] == str(table)
        assert config.origin["overrides"] == overrides
        result = validate(plain, *[f"--set={text}" for text in overrides])
        assert result.exit_code == 0, result.output


@pytest.mark.slow  # an optimisation (~15 s on an idle machine)
@pytest.mark.parametrize("override, key, words", [
    ("gait.path=out/opt/optimize.parquet", "gait.path", ["{from: OUT/NAME/optimize.parquet, point: K}"]),
    ("gait.path={from: out/missing.parquet, point: 0}", "gait.path.from", ["no such file"]),
    ("gait.path={from: out/opt/optimize.parquet, point: 7}", "gait.path.point", ["has no point 7"]),
    ("gait.path.form=out/opt/optimize.parquet", "gait.path.form", ["gait.path.from=..."]),
])
def test_case8_a_bad_set_gait_path_names_the_argument(optimum, tmp_path, monkeypatch, override, key, words):
    folder, _, _ = optimum
    plain = write(tmp_path, "p.yaml", {"study": "stability"})
    monkeypatch.chdir(folder)
    line = refused(validate(plain, "--set", override), key, *words)
    assert line.startswith("error: --set: ")


# --- case 9: meaningless input --------------------------------------------------------------------

@pytest.mark.parametrize("config, key", [
    ({"robot": {"torso": {"mass": 30.0}}}, "robot.torso.mass"),
    ({"gait": {"step_angle": 0.3}}, "gait.step_angle"),
    ({"sweep": {"torso.mass": [10.0, 20.0]}}, "sweep.torso.mass"),
    ({"gait": {"path": {"from": "out/opt/optimize.parquet", "point": 0}}}, "gait.path"),
    ({"robot": {"from": HEAVY_TORSO, "torso": {"mass": 3.0}}}, "robot.torso.mass"),
])
def test_case9_the_passive_study_refuses_keys_it_does_not_read(tmp_path, config, key):
    path = write(tmp_path, "p.yaml", {"study": "passive", **config})
    refused(validate(path), key, "the passive study reads only robot.radius, robot.gravity")


def test_case9_a_set_key_the_passive_study_does_not_read_names_the_argument(tmp_path):
    path = write(tmp_path, "p.yaml", {"study": "passive"})
    refused(validate(path, "--set", "robot.torso.mass=20"), "--set robot.torso.mass", "would change nothing")


def test_case9_a_robot_file_for_the_passive_study_warns_of_what_it_ignores(tmp_path):
    """One robot file serves every study (``make report ROBOT=...``): the passive walker takes
    its radius and gravity, says which keys it ignores, and runs the config it would without it."""
    path = write(tmp_path, "p.yaml", {"study": "passive", "sweep": {"radius": [0.0, 0.5]}})
    result = validate(path, "--robot", HEAVY_TORSO)
    assert result.exit_code == 0, result.output
    warning = [line for line in result.stderr.splitlines() if line.startswith("warning: ")]
    assert len(warning) == 1 and "robot.torso.mass" in warning[0] and "robot.leg_length" in warning[0]
    with_file, without = load_composed(path, robot_file=HEAVY_TORSO), load_composed(path)
    assert config_hash(with_file) == config_hash(without)
    assert with_file.origin["robot"]["ignored"][0] == "robot.leg_length"


@pytest.mark.parametrize("section, key, words", [
    ({"weights": [-1.0, 1.0, 1.0]}, "optimize.weights[0]", ["greater than or equal to 0"]),
    ({"weights": [0.0, 0.0, 0.0]}, "optimize", ["weights: all zero"]),
    ({"free": ["torso_angle", "step_angle", "torso_angle"]}, "optimize.free", ["torso_angle named more than once"]),
])
def test_case9_optimize_weights_and_free_variables(tmp_path, section, key, words):
    path = write(tmp_path, "o.yaml", {"study": "optimize", "optimize": section})
    refused(validate(path), key, *words)


def test_case9_all_zero_weights_are_fine_when_the_mfpt_decides(tmp_path):
    path = write(tmp_path, "o.yaml", {"study": "optimize", "optimize": {
        "weights": [0.0, 0.0, 0.0], "mfpt": {"height_std": 0.01, "weight": 1.0}}})
    assert validate(path).exit_code == 0


def test_case9_ground_heights_beyond_the_last_step_are_refused(tmp_path):
    path = write(tmp_path, "s.yaml", {"study": "simulation", "simulation": {"steps": 2, "ground": [0.0, 0.01, 0.02]}})
    refused(validate(path), "simulation", "3 heights for 2 steps")
    fits = write(tmp_path, "f.yaml", {"study": "simulation", "simulation": {"steps": 3, "ground": [0.0, 0.01, 0.02]}})
    assert validate(fits).exit_code == 0


@pytest.mark.parametrize("text", ["", "# only a comment\n", "{}\n"])
def test_case9_an_empty_robot_file_is_refused(tmp_path, text):
    robot = write(tmp_path, "r.yaml", text)
    config = write(tmp_path, "c.yaml", {"study": "stability"})
    refused(validate(config, "--robot", robot), "(top level)", "empty robot file")
    beside = write(tmp_path, "b.yaml", {"study": "stability", "robot": {"from": "r.yaml"}})
    refused(validate(beside), "(top level)", "empty robot file")


# --- case 10: messages ------------------------------------------------------------------------------

@pytest.mark.parametrize("section, value, expected", [
    ("simulation", {"kp": [1.0, 2.0]}, "too few values: expected 4"),
    ("simulation", {"kd": [1.0, 2.0, 3.0, 4.0, 5.0]}, "too many values: expected at most 4, got 5"),
    ("floquet", {"kp": [1.0]}, "too few values: expected 4"),
])
def test_case10_a_short_or_long_list_says_how_many(tmp_path, section, value, expected):
    key = next(iter(value))
    path = write(tmp_path, "c.yaml", {"study": section, section: value})
    refused(validate(path), f"{section}.{key}", expected)


@pytest.mark.parametrize("study, value, key, words", [
    ("terrain", {"height_std": [-0.01]}, "terrain.height_std[0]", ["greater than or equal to 0"]),
    ("terrain", {"height_std": -0.01}, "terrain.height_std", ["greater than or equal to 0"]),
    ("terrain", {"height_std": "a"}, "terrain.height_std", ["a valid number or a list"]),
    ("optimize", {"torque_max": "a"}, "optimize.torque_max", ["a valid number or a list"]),
    ("optimize", {"torque_max": [1.0, 2.0]}, "optimize.torque_max", ["too few values: expected 4"]),
    ("optimize", {"xi_c": [16.0, "a"]}, "optimize.xi_c[1]", ["a valid number"]),
])
def test_case10_key_paths_carry_no_union_tags(tmp_path, study, value, key, words):
    path = write(tmp_path, "c.yaml", {"study": study, study: value})
    result = validate(path)
    refused(result, key, *words)
    errors = [line for line in result.stderr.splitlines() if line.startswith("error: ")]
    assert len(errors) == 1, errors  # one value, one message: not one per member of the union
    for tag in ("constrained-float", "float", "tuple["):
        assert f".{tag}" not in errors[0].split(": ")[2], errors[0]


# --- case 12: the workers do not change an optimum ------------------------------------------------

BLAS = table_of("blas", "the BLAS threads a point ran with",
                ("threads", "int64", "-", "largest num_threads of the loaded BLAS libraries"))


def blas_point(robot, gait, options=None) -> dict:
    from threadpoolctl import threadpool_info

    threads = max(info["num_threads"] for info in threadpool_info() if info["user_api"] == "blas")
    return {"blas": [{"threads": threads, "status": "ok"}]}


@pytest.fixture
def blas_study(monkeypatch):
    from arcstudy.sweep import registry

    spec = StudySpec(name="blas_threads", table="blas", run=blas_point, description="test: BLAS threads",
                     tables=(BLAS,))
    monkeypatch.setitem(registry.STUDIES, "blas_threads", spec)
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(filter(None, [TESTS_DIR, os.environ.get("PYTHONPATH")])))


@pytest.mark.parametrize("workers", [pytest.param(1), pytest.param(2, marks=pytest.mark.slow)])
def test_case12_every_point_runs_on_one_blas_thread(tmp_path, blas_study, workers):
    """The cause of case 12: in-process points had the machine's BLAS threads, loky's workers one
    each. (The parent is set to 2 threads, as a 2-core machine has by default.)"""
    from threadpoolctl import threadpool_limits

    from arcstudy.sweep.runner import run_sweep

    config = parse_config({"study": "blas_threads", "sweep": {"radius": [0.0, 0.1, 0.2]}})
    with threadpool_limits(2, user_api="blas"):
        table = run_sweep(config, tmp_path, workers=workers, progress=False, batch_size=1).read_table()
    assert list(table["threads"]) == [1, 1, 1]


@pytest.mark.slow  # an optimisation (~15 s on an idle machine)
def test_case12_an_optimum_is_bitwise_the_same_whatever_the_workers_and_batches(tmp_path):
    """The issue's reproduction, smaller: an SLSQP optimum of the paper's path under friction (19
    iterations at R = 0.5), in-process with 2 BLAS threads and in 2 loky workers, batch sizes 1 and 2."""
    from threadpoolctl import threadpool_limits

    from arcstudy.sweep.runner import run_sweep

    config = parse_config({"name": "opt", "study": "optimize", "optimize": {"starts": 1, "simulate": False},
                           "sweep": {"radius": [0.5, 0.25]}})
    tables = []
    for workers, batch in ((1, 2), (2, 1)):
        with threadpool_limits(2, user_api="blas"):
            result = run_sweep(config, tmp_path / f"w{workers}", workers=workers, progress=False, batch_size=batch)
        tables.append(result.read_table().drop(columns=["seconds"]))  # wall time: the one column that may differ
    assert (tables[0]["status"] == "ok").all()
    pd.testing.assert_frame_equal(tables[0], tables[1], check_exact=True)
    assert np.array_equal(tables[0]["objective_value"].to_numpy(), tables[1]["objective_value"].to_numpy())
