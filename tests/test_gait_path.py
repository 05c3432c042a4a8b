"""``gait: {path: {from: OUT/NAME/optimize.parquet, point: K}}``: another study runs an optimum's gait.

The check is the physics, not the copied numbers: the full simulation of the composed config walks
the optimum's cycle (its xi equals the optimum's analytic xi_c to the map-vs-simulation tolerance of
the optimize study's check) and the optimum's step duration.
"""

import json

import numpy as np
import pandas as pd
import pytest
import yaml
from click.testing import CliRunner

from arcstudy.cli import main
from arcstudy.studies.optimize.point import SIM_MAP_TOL
from arcstudy.sweep.compose import load_config
from arcstudy.sweep.config import config_hash


def sweep(config: dict, folder, name: str):
    path = folder / f"{name}.yaml"
    path.write_text(yaml.safe_dump({"name": name, **config}))
    return CliRunner().invoke(main, ["sweep", str(path), "--out", str(folder / "out"), "--quiet", "--workers", "1"])


@pytest.fixture(scope="module")
def optimum(tmp_path_factory):
    """One optimised point (R = 0.5, no friction limit, two free groups) run by the CLI into OUT."""
    folder = tmp_path_factory.mktemp("gait-path")
    result = sweep({"study": "optimize", "robot": {"radius": 0.5},
                    "optimize": {"free": ["stance_extension", "torso_angle"], "friction": None,
                                 "clearance": 0.002, "delta2_max": 0.999, "starts": 1, "simulate": False},
                    "sweep": {"torso.mass": [15.0]}}, folder, "opt")
    assert result.exit_code == 0, result.output
    table = folder / "out" / "opt" / "optimize.parquet"
    row = pd.read_parquet(table).iloc[0]
    assert row["status"] == "ok"
    return folder, table, row


def test_a_simulation_from_gait_path_walks_the_optimum(optimum):
    folder, table, row = optimum
    # relative to the config file's folder, as a robot file's path; no robot.radius: the optimum's
    result = sweep({"study": "simulation", "gait": {"path": {"from": "out/opt/optimize.parquet", "point": 0}},
                    "simulation": {"steps": 4, "sample_rate": 0.0}}, folder, "sim")
    assert result.exit_code == 0, result.output
    sim = pd.read_parquet(folder / "out" / "sim" / "simulation.parquet")
    assert (sim["status"] == "ok").all() and len(sim) == 4
    assert (sim["radius"] == row["radius"]).all()
    # the torso angle is the optimum's, not recalibrated, and the cycle is the optimum's
    np.testing.assert_allclose(sim["torso_angle"], row["torso_angle"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(sim["xi_sim"], row["xi_c"], rtol=SIM_MAP_TOL)
    # the optimum's step duration: its step length over its average speed (the optimize study's
    # speed is from the along-path quadrature, an independent route to the simulated duration)
    step_length = sim["x_origin"].diff().dropna().to_numpy()
    np.testing.assert_allclose(step_length / sim["duration"].to_numpy()[:-1], row["speed"], rtol=1e-6)
    manifest = json.loads((folder / "out" / "sim" / "manifest.json").read_text())
    came = manifest["composed_from"]["gait"]
    assert came["point"] == 0 and came["file"].endswith("out/opt/optimize.parquet")
    assert came["robot_adopted"] == {"radius": row["radius"], "leg_length": row["leg_length"]}
    assert manifest["config"]["simulation"]["calibrate_xi"] is None


def test_keys_beside_path_win_and_the_gait_is_in_the_hash(optimum):
    folder, table, row = optimum
    base = {"study": "simulation", "gait": {"path": {"from": str(table), "point": 0}}}
    (folder / "a.yaml").write_text(yaml.safe_dump(base))
    (folder / "b.yaml").write_text(yaml.safe_dump({**base, "gait": {**base["gait"], "step_angle": 0.2}}))
    (folder / "c.yaml").write_text(yaml.safe_dump({**base, "simulation": {"calibrate_xi": 16.27}}))
    a, b, c = (load_config(folder / f"{n}.yaml") for n in "abc")
    assert a.gait.torso_angle == row["torso_angle"] and a.gait.stance_extension == row["stance_extension"]
    assert b.gait.step_angle == 0.2 and b.gait.torso_angle == row["torso_angle"]
    assert config_hash(a) != config_hash(b)
    assert c.options.calibrate_xi == 16.27  # a calibration the config states is kept


@pytest.mark.parametrize("spec, key, words", [
    ({"from": "missing.parquet", "point": 0}, "gait.path.from", "no such file"),
    ({"from": "out/opt/optimize.parquet", "point": 5}, "gait.path.point", "has no point 5"),
    ({"from": "out/sim/simulation.parquet", "point": 0}, "gait.path.from", "not an optimize table"),
    ({"from": "bad.parquet", "point": 0}, "gait.path.point", "has no optimum (status 'infeasible'"),
    ({"from": "out/opt/optimize.parquet"}, "gait.path", "expected {from:"),
    ({"from": "out/opt/optimize.parquet", "point": "two"}, "gait.path.point", "an integer"),
])
def test_bad_gait_paths_are_config_errors(optimum, spec, key, words):
    folder, table, row = optimum
    if not (folder / "out" / "sim" / "simulation.parquet").exists():
        assert sweep({"study": "simulation", "robot": {"radius": 0.5}, "simulation": {"steps": 1}},
                     folder, "sim").exit_code == 0
    bad = pd.read_parquet(table)
    bad["status"] = "infeasible"
    bad.to_parquet(folder / "bad.parquet")
    result = sweep({"study": "simulation", "gait": {"path": spec}}, folder, "broken")
    assert result.exit_code == 2, result.output
    assert f"broken.yaml: {key}: " in result.output and words in result.output
    assert "Traceback" not in result.output


# --- arcstudy gait: sections to paste (issue 18) ----------------------------------------------------

@pytest.mark.slow
def test_the_pasted_sections_of_arcstudy_gait_reproduce_the_optimum(optimum, tmp_path):
    """What `arcstudy gait` prints, pasted into a config, composes what `gait.path` does (radius and
    calibration included), and the stability study of it walks the optimum's cycle."""
    from arcstudy.studies.stability.point import run_point

    folder, table, row = optimum
    printed = CliRunner().invoke(main, ["gait", str(table), "--point", "0", "--study", "simulation"])
    assert printed.exit_code == 0, printed.output
    pasted = yaml.safe_load(printed.stdout)
    assert pasted["robot"]["radius"] == row["radius"] and pasted["simulation"] == {"calibrate_xi": None}
    (tmp_path / "pasted.yaml").write_text(yaml.safe_dump({"name": "g", "study": "simulation", **pasted}))
    (tmp_path / "named.yaml").write_text(yaml.safe_dump(
        {"name": "g", "study": "simulation", "gait": {"path": {"from": str(table), "point": 0}}}))
    a, b = load_config(tmp_path / "pasted.yaml"), load_config(tmp_path / "named.yaml")
    assert config_hash(a) == config_hash(b)
    # Without --study, the sections for a study that does not calibrate: stability's map at them is
    # the optimum's cycle (the optimize study's xi_c and delta2 come from the same design route).
    plain = yaml.safe_load(CliRunner().invoke(main, ["gait", str(table)]).stdout)
    (tmp_path / "stability.yaml").write_text(yaml.safe_dump({"study": "stability", **plain}))
    config = load_config(tmp_path / "stability.yaml")
    cycle = run_point(config.robot.to_params(), config.gait.to_params())["stability"][0]
    np.testing.assert_allclose([cycle["xi_c"], cycle["delta2"]], [row["xi_c"], row["delta2"]], rtol=1e-12)


@pytest.mark.parametrize("args, key, words", [
    (["--point", "5"], "--point", "has no point 5"),
    (["--study", "nope"], "--study", "unknown study 'nope'"),
    (["--study", "passive"], "--study", "uses no gait"),
])
def test_arcstudy_gait_errors_name_its_own_argument(optimum, args, key, words):
    folder, table, row = optimum
    result = CliRunner().invoke(main, ["gait", str(table), *args])
    assert result.exit_code == 2, result.output
    assert result.stderr.startswith(f"error: {table}: {key}: ") and words in result.stderr
    assert "--point." not in result.stderr and "Traceback" not in result.output


def test_arcstudy_gait_names_the_table_argument_for_a_file_that_is_not_one(tmp_path):
    path = tmp_path / "not.parquet"
    path.write_text("no")
    result = CliRunner().invoke(main, ["gait", str(path)])
    assert result.exit_code == 2 and result.stderr.startswith(f"error: {path}: TABLE: ")


def test_the_pasted_robot_carries_the_optimize_configs_robot(optimum, tmp_path):
    """An optimum found for another robot is pasted with that robot: the values of the optimize
    config's robot (and of its swept robot keys, at that point) that are not the defaults."""
    import json as json_module

    import pyarrow.parquet as pq

    from arcstudy.sweep.gait_source import pasted_optimum
    from arcstudy.sweep.store import METADATA_KEY

    folder, table, row = optimum
    arrow = pq.read_table(table)
    provenance = json_module.loads(arrow.schema.metadata[METADATA_KEY])
    provenance["config"]["robot"]["torso"]["mass"] = 25.0
    provenance["config"]["sweep"] = {"thigh.com": [0.15]}
    arrow = arrow.append_column("thigh.com", pa_array([0.15] * arrow.num_rows))
    arrow = arrow.replace_schema_metadata({**arrow.schema.metadata, METADATA_KEY: json_module.dumps(provenance)})
    pq.write_table(arrow, tmp_path / "optimize.parquet")
    sections = pasted_optimum(tmp_path / "optimize.parquet", 0, "simulation")
    assert sections["robot"] == {"radius": row["radius"], "leg_length": row["leg_length"],
                                 "torso": {"mass": 25.0}, "thigh": {"com": 0.15}}


def pa_array(values):
    import pyarrow as pa

    return pa.array(values, type=pa.float64())
