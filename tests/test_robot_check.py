"""`arcstudy robot FILE`: the designer's figures against the symbolic model, warnings, exit codes."""

from __future__ import annotations

import math

import numpy as np
import pytest
from click.testing import CliRunner
from conftest import REPO_ROOT

from arcstudy.cli import main
from arcstudy.model.biped import Biped
from arcstudy.sweep.robot_check import check_robot


@pytest.mark.parametrize("robot", sorted((REPO_ROOT / "robots").glob("*.yaml")), ids=lambda p: p.stem)
def test_figures_match_the_derived_model(robot):
    """Closed forms of the check against the Lagrangian model (an independent route): the CoM of
    the model standing straight (th3 = 0, legs vertical, torso upright: th1 = th2 = pi), and the
    swing leg's own mass-matrix entry d^2T/d(th2')^2, its inertia about the hip. Round-off."""
    summary = check_robot(robot)
    params = summary.robot.to_params().replace(radius=0.0)
    biped = Biped(params)
    leg = params.leg_length
    standing = np.array([leg, leg, math.pi, math.pi, 0.0])
    assert summary.total_mass == pytest.approx(biped.total_mass, rel=1e-12)
    assert summary.com_height == pytest.approx(float(biped.com(standing)[1]), rel=1e-12)
    assert summary.leg_inertia_hip == pytest.approx(float(biped.mass_matrix(standing)[3, 3]), rel=1e-12)
    assert summary.pendulum_frequency == pytest.approx(math.sqrt(params.gravity / summary.com_height))
    assert summary.warnings == []


def test_unset_keys_are_listed_and_implausible_values_warn_with_exit_0(tmp_path):
    path = tmp_path / "odd.yaml"
    path.write_text("leg_length: 0.8\nthigh: {mass: 160.0, com: 0.9}\nshank: {com: 0.85}\n")
    summary = check_robot(path)
    defaults = {key: (value, unit) for key, value, unit in summary.defaults}
    assert defaults["torso.mass"] == (15.0, "kg") and defaults["gravity"] == (9.81, "m s^-2")
    assert "thigh.mass" not in defaults and "leg_length" not in defaults
    result = CliRunner().invoke(main, ["robot", str(path)])
    assert result.exit_code == 0, result.output
    assert "total mass M:" in result.stdout and "defaults taken:" in result.stdout
    warnings = [line for line in result.stderr.splitlines() if line.startswith("warning: ")]
    assert any("thigh.com" in w for w in warnings) and any("shank.com" in w for w in warnings)
    assert any("thigh.mass" in w and "10x" in w for w in warnings)


def test_invalid_robot_file_exits_2_naming_file_and_key(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("torso: {mass: 0}\n")
    result = CliRunner().invoke(main, ["robot", str(path)])
    assert result.exit_code == 2
    assert result.stderr.startswith(f"error: {path}: torso.mass: ") and "Traceback" not in result.output
