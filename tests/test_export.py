"""The MJCF and URDF exports: they load in MuJoCo's official bindings and in yourdfpy, read back
the robot file's masses, inertias and lengths exactly, and MuJoCo's mass matrix and gravity
forces, taken through the rolling foot's constraint, are the tool's D(q) and H(q, 0)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from arcstudy.cli import main
from arcstudy.export import export_robot
from arcstudy.export.coordinates import extended_map, qpos_from_tool, rolling_jacobian
from arcstudy.model.biped import Biped
from arcstudy.model.params import RobotParams, robot_from_config
from arcstudy.sweep.compose import read_robot_file

REPO = Path(__file__).resolve().parents[1]
ROBOT_FILES = sorted((REPO / "robots").glob("*.yaml"))

mujoco = pytest.importorskip("mujoco", reason="mujoco is not installed (pip install 'arcstudy[mujoco]')")


def _robot(path: Path) -> RobotParams:
    return robot_from_config(read_robot_file(path)[0])


def _mj(robot: RobotParams):
    model = mujoco.MjModel.from_xml_string(export_robot(robot, "mjcf"))
    return model, mujoco.MjData(model)


def _expected_links(robot: RobotParams) -> dict:
    """(mass, inertia, CoM along the link's axis) by link, as the robot file states them."""
    links = {"torso": (robot.torso_mass, robot.torso_inertia, robot.torso_com)}
    for side in "ab":
        links[f"thigh_{side}"] = (robot.thigh_mass, robot.thigh_inertia, -robot.thigh_com)
        links[f"shank_{side}"] = (robot.shank_mass, robot.shank_inertia, robot.shank_com)
    return links


@pytest.mark.parametrize("path", ROBOT_FILES, ids=lambda p: p.stem)
def test_mjcf_round_trip(path):
    robot = _robot(path)
    model, _ = _mj(robot)
    assert (model.nq, model.nv, model.nu) == (7, 7, 4)
    for name, (mass, inertia, com) in _expected_links(robot).items():
        body = model.body(name)
        assert body.mass[0] == pytest.approx(mass, abs=1e-12)
        np.testing.assert_allclose(body.inertia, [inertia] * 3, rtol=0, atol=1e-12)
        np.testing.assert_allclose(body.ipos, [0.0, 0.0, com], rtol=0, atol=1e-12)
    for side in "ab":
        assert model.body(f"shank_{side}").pos[2] == pytest.approx(-robot.leg_length, abs=1e-12)
        assert model.joint(f"knee_{side}").qpos0[0] == pytest.approx(robot.leg_length, abs=1e-12)
        assert model.joint(f"hip_{side}").qpos0[0] == pytest.approx(math.pi, abs=1e-12)
        foot = model.geom(f"foot_{side}")
        assert foot.size[0] == pytest.approx(robot.radius, abs=1e-12)
        assert foot.pos[2] == pytest.approx(robot.radius, abs=1e-12)  # arc centre R up from the tip
    assert model.opt.gravity[2] == pytest.approx(-robot.gravity, abs=1e-12)
    assert sorted(model.actuator(i).name for i in range(model.nu)) == ["hip_a", "hip_b", "knee_a", "knee_b"]


@pytest.mark.parametrize("path", ROBOT_FILES, ids=lambda p: p.stem)
def test_urdf_round_trip(path, tmp_path):
    yourdfpy = pytest.importorskip("yourdfpy", reason="yourdfpy (dev extra) is not installed")
    robot = _robot(path)
    file = tmp_path / "robot.urdf"
    file.write_text(export_robot(robot, "urdf"))
    urdf = yourdfpy.URDF.load(str(file), load_meshes=False, build_scene_graph=False)
    links = {link.name: link for link in urdf.robot.links}
    for name, (mass, inertia, com) in _expected_links(robot).items():
        inertial = links[name].inertial
        assert inertial.mass == pytest.approx(mass, abs=1e-12)
        np.testing.assert_allclose(inertial.inertia, np.eye(3) * inertia, rtol=0, atol=1e-12)
        np.testing.assert_allclose(inertial.origin[:3, 3], [0.0, 0.0, com], rtol=0, atol=1e-12)
    joints = {joint.name: joint for joint in urdf.robot.joints}
    assert [joints[n].type for n in ("base_x", "base_z", "base_pitch", "hip_a", "knee_a", "hip_b", "knee_b")] == [
        "prismatic", "prismatic", "revolute", "revolute", "prismatic", "revolute", "prismatic"]
    for side in "ab":
        assert joints[f"knee_{side}"].origin[2, 3] == pytest.approx(-robot.leg_length, abs=1e-12)
        foot = links[f"shank_{side}"].collisions[0]
        assert foot.geometry.cylinder.radius == pytest.approx(robot.radius, abs=1e-12)
        assert foot.origin[2, 3] == pytest.approx(robot.radius, abs=1e-12)
        # the cylinder's axis is the lateral one (y)
        np.testing.assert_allclose(np.abs(foot.origin[:3, 2]), [0.0, 1.0, 0.0], atol=1e-12)
    assert joints["base_z"].origin[2, 3] == pytest.approx(robot.leg_length, abs=1e-12)


def _configurations(seed=0, n=4):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield np.array([rng.uniform(0.7, 0.9), rng.uniform(0.7, 0.9), rng.uniform(2.6, 3.6),
                        rng.uniform(2.6, 3.6), rng.uniform(-0.4, 0.4)])


@pytest.mark.parametrize("radius", [0.0, 0.25, 0.5, 0.75, 1.2])
def test_mass_matrix_through_the_rolling_constraint(radius):
    """D(q) = J^T M_mj J with J = d qpos / d q of the rolling foot (and, without the constraint,
    the tool's free-hip 7x7 matrix = T^T M_mj T), to 1e-10; gravity: H(q, 0) = J^T qfrc_bias."""
    robot = RobotParams(radius=radius, torso_mass=12.0, thigh_com=0.25, shank_inertia=0.07)
    biped = Biped(robot)
    model, data = _mj(robot)
    M = np.zeros((7, 7))
    for q in _configurations():
        for stance in "ab":
            data.qpos[:] = qpos_from_tool(q, radius, stance)
            data.qvel[:] = 0.0
            mujoco.mj_forward(model, data)
            mujoco.mj_fullM(model, data, M)
            J = rolling_jacobian(q, radius, stance)
            np.testing.assert_allclose(J.T @ M @ J, biped.mass_matrix(q), rtol=0, atol=1e-10)
            qe, _ = biped.extended_state(q, np.zeros(5))
            T = extended_map(stance)
            np.testing.assert_allclose(T.T @ M @ T, biped.mass_matrix_ext(qe), rtol=0, atol=1e-10)
            np.testing.assert_allclose(J.T @ data.qfrc_bias, biped.bias(q, np.zeros(5)), rtol=0, atol=1e-10)
            # the stance foot's arc: centre R above the contact point N = (-R th3, 0)
            if radius > 0:
                centre = data.geom(f"foot_{stance}").xpos
                np.testing.assert_allclose(centre[[0, 2]], [-radius * q[4], radius], rtol=0, atol=1e-12)
            np.testing.assert_allclose(data.subtree_com[1][[0, 2]], biped.com(q), rtol=0, atol=1e-12)


def test_rolling_jacobian_is_the_derivative():
    """J of the rolling map against central differences (the J the mass-matrix check rests on)."""
    q = np.array([0.82, 0.77, 3.1, 3.25, -0.08])
    J = rolling_jacobian(q, 0.4, "b")
    eps = 1e-6
    for j in range(5):
        dq = np.zeros(5)
        dq[j] = eps
        numeric = (qpos_from_tool(q + dq, 0.4, "b") - qpos_from_tool(q - dq, 0.4, "b")) / (2 * eps)
        np.testing.assert_allclose(J[:, j], numeric, atol=1e-8)


def test_cli_export(tmp_path):
    runner = CliRunner()
    out = tmp_path / "paper.xml"
    result = runner.invoke(main, ["export", str(REPO / "robots/paper.yaml"), "--format", "mjcf", "-o", str(out)])
    assert result.exit_code == 0, result.output
    model = mujoco.MjModel.from_xml_path(str(out))
    assert model.body("torso").mass[0] == pytest.approx(15.0, abs=1e-12)
    result = runner.invoke(main, ["export", str(REPO / "robots/paper.yaml"), "--format", "urdf"])
    assert result.exit_code == 0 and result.output.startswith("<?xml") and "<robot" in result.output


def test_cli_export_bad_robot_file(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("torso: {mass: -1}\n")
    result = CliRunner().invoke(main, ["export", str(bad), "--format", "urdf"])
    assert result.exit_code == 2
    assert "bad.yaml" in result.output and "torso.mass" in result.output and "Traceback" not in result.output
    result = CliRunner().invoke(main, ["export", str(bad), "--format", "sdf"])
    assert result.exit_code == 2


def test_cli_export_unwritable_output(tmp_path):
    result = CliRunner().invoke(main, ["export", str(REPO / "robots/paper.yaml"), "--format", "mjcf",
                                       "-o", str(tmp_path / "missing" / "robot.xml")])
    assert result.exit_code == 2 and "cannot write" in result.output and "Traceback" not in result.output
