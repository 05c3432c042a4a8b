"""The tool's controller on MuJoCo's soft-contact plant (simulation: {engine: mujoco}): the plant's
own angular momentum against the tool's, convergence to the rigid model as the contact stiffens,
determinism, falls under the tool's outcome names, steps as boxes, and the options' validation."""

from __future__ import annotations


import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from arcstudy.cli import main
from arcstudy.model.params import GaitParams, RobotParams
from arcstudy.sim.hybrid import Simulator, cycle_start_state
from arcstudy.sim.outcomes import OUTCOMES
from arcstudy.studies.common import prepare
from arcstudy.studies.simulation.options import SimulationOptions

mujoco = pytest.importorskip("mujoco", reason="mujoco is not installed (pip install 'arcstudy[mujoco]')")

from arcstudy.export.coordinates import qpos_from_tool, rolling_jacobian  # noqa: E402
from arcstudy.export.mjcf import MujocoContact  # noqa: E402
from arcstudy.sim.mujoco_sim import MujocoSimulator, terrain_boxes  # noqa: E402
from arcstudy.studies.simulation import mujoco as mujoco_simulation  # noqa: E402
from arcstudy.studies.mujoco_options import MujocoOptions  # noqa: E402

STIFF = MujocoContact(timestep=2e-5, solref=(4e-4, 1.0))


@pytest.fixture(scope="module")
def gait():
    return prepare(RobotParams(radius=0.5), GaitParams(), calibrate_xi=16.27)


def _rigid(g, steps, xi_scale=1.0, ground=None):
    q0, dq0 = cycle_start_state(g.biped, g.path, g.map.xi_c, xi_scale=xi_scale)
    return Simulator(g.biped, g.path, engine="fast", sample_rate=0).run(q0, dq0, steps, record=False, ground=ground)


def test_option_defaults_are_the_exports():
    assert MujocoOptions().contact() == MujocoContact()
    assert MujocoOptions(friction=None).contact(0.6).friction == 0.6
    assert MujocoOptions(friction=0.3).contact(0.6).friction == 0.3


def test_xi_is_the_plants_own_angular_momentum(gait):
    """sigma about the point under the stance foot's centre, from MuJoCo's bodies, equals the tool's
    S(q) q' on a rolling state (for either stance leg)."""
    sim = MujocoSimulator(gait.biped, gait.path)
    model, data = sim.build()
    sim._foot = {side: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"foot_{side}") for side in "ab"}
    q, dq = cycle_start_state(gait.biped, gait.path, gait.map.xi_c)
    q = q + np.array([0.01, -0.02, 0.03, -0.05, -0.04])
    dq = dq + np.array([0.1, -0.2, 0.3, 0.4, -0.1])
    expected = 0.5 * float(gait.biped.momentum_row(q) @ dq) ** 2
    for stance in "ab":
        data.qpos[:] = qpos_from_tool(q, 0.5, stance)
        data.qvel[:] = rolling_jacobian(q, 0.5, stance) @ dq
        mujoco.mj_forward(model, data)
        assert sim.xi(model, data, stance, 0.0) == pytest.approx(expected, rel=1e-10)


@pytest.mark.slow
def test_stiffer_contact_comes_closer_to_the_rigid_step(gait):
    """One step from the cycle, three settings: the pre-impact xi approaches the rigid model's at
    every stiffening of the contact (with the timestep shrunk); at the stiffest xi and the step's
    duration agree within 0.1 %."""
    rigid = _rigid(gait, 1).steps[0]
    q0, dq0 = cycle_start_state(gait.biped, gait.path, gait.map.xi_c)
    errors = []
    for contact in (MujocoContact(timestep=2e-4, solref=(0.005, 1.0)), MujocoContact(), STIFF):
        step = MujocoSimulator(gait.biped, gait.path, contact=contact).run(q0, dq0, 1).steps[0]
        assert step.status == "ok"
        errors.append((abs(step.xi_pre / rigid.xi_pre - 1), abs(step.duration / rigid.duration - 1)))
    # xi at every stiffening; one step's duration is quantised by the timestep (2e-4 s of 0.6 s), so
    # only its value at the stiffest is checked (the period's convergence over ten steps is the
    # soft-contact-convergence config's)
    for softer, stiffer in zip(errors, errors[1:]):
        assert stiffer[0] < softer[0]
    assert errors[-1][0] < 1e-3 and errors[-1][1] < 1e-3


def _options(**mj):
    return SimulationOptions(engine="mujoco", steps=2, sample_rate=20.0, mujoco=MujocoOptions(**mj))


@pytest.mark.slow
def test_same_run_twice_is_bitwise_identical():
    options = _options(timestep=2e-4, solref=(0.004, 1.0))
    first = mujoco_simulation.run_point(RobotParams(radius=0.5), GaitParams(), options)
    second = mujoco_simulation.run_point(RobotParams(radius=0.5), GaitParams(), options)
    for table in ("simulation", "trajectory"):
        a, b = pd.DataFrame(first[table]), pd.DataFrame(second[table])
        assert len(a) > 0 and a.equals(b)
        numeric = a.select_dtypes("number").to_numpy()
        assert np.array_equal(numeric, b.select_dtypes("number").to_numpy(), equal_nan=True)
    assert list(first["simulation"]["step_status"]) == ["ok", "ok"]
    # the first step's length is the contact's advance on the plant: the rigid path's within 2 %
    # (the soft foot creeps by millimetres a step, D154); the last is the path's by definition
    from arcstudy.analysis.speed import step_length
    from arcstudy.studies.common import prepare

    g = prepare(RobotParams(radius=0.5), GaitParams(), options.calibrate_xi)
    lengths = first["simulation"]["step_length"]
    assert lengths[0] == pytest.approx(step_length(g.biped, g.path), rel=0.02)


def test_a_slow_start_rocks_back_in_both(gait):
    q0, dq0 = cycle_start_state(gait.biped, gait.path, gait.map.xi_c, xi_scale=0.3)
    rigid = _rigid(gait, 1, xi_scale=0.3)
    soft = MujocoSimulator(gait.biped, gait.path).run(q0, dq0, 1)
    assert rigid.status == "rocked_back" and soft.status == "rocked_back"
    assert soft.status in OUTCOMES


@pytest.mark.slow
def test_a_step_up_on_boxes():
    """5 mm up at R = 0.25: the plant lands on the box placed from the rigid footholds, with the
    rigid model's pre-impact xi within 1 %; 8 cm up it does not walk (a named outcome)."""
    g = prepare(RobotParams(radius=0.25), GaitParams(), calibrate_xi=16.27)
    options = SimulationOptions(engine="mujoco", steps=2, sample_rate=0.0, ground=(0.005,))
    table = mujoco_simulation.run_point(g.robot, GaitParams(), options)["simulation"]
    rigid = _rigid(g, 2, ground=(0.005,))
    assert list(table["step_status"]) == ["ok", "ok"]
    assert table["y_origin"][1] == pytest.approx(0.005, abs=1e-15)
    assert table["xi_sim"][0] == pytest.approx(rigid.steps[0].xi_pre, rel=1e-2)
    high = SimulationOptions(engine="mujoco", steps=1, sample_rate=0.0, ground=(0.08,))
    table = mujoco_simulation.run_point(g.robot, GaitParams(), high)["simulation"]
    assert table["status"] in OUTCOMES and table["status"] != "touchdown"


def test_boxes_sit_between_the_footholds():
    class Step:
        def __init__(self, x, y, h, status="ok"):
            self.x_origin, self.y_origin, self.ground_height, self.status = x, y, h, status
    steps = [Step(0.0, 0.0, 0.01), Step(0.2, 0.01, -0.02), Step(0.41, -0.01, 0.0)]
    boxes = terrain_boxes(steps, 0.5, 0.12, -0.12, 0.2)
    assert [top for _, _, top in boxes] == [0.0, 0.01, -0.01]
    assert boxes[1][0] == pytest.approx(0.5 * ((0.0 + 0.06) + (0.2 - 0.06)))
    assert all(a[1] == b[0] for a, b in zip(boxes, boxes[1:]))
    # a step the rigid run did not complete still gets its level, one designed step on
    fell = terrain_boxes([Step(0.0, 0.0, 0.08, "trip")], 0.25, 0.12, -0.12, 0.2)
    assert [top for _, _, top in fell] == [0.0, 0.08] and fell[0][1] > 0.0


@pytest.mark.parametrize("section, fragment", [
    ("{solref: [0.0001, 1.0]}", "below 2 timesteps"),
    ("{timestep: 0.0003}", "whole number"),
    ("{solrf: [0.002, 1.0]}", "simulation.mujoco.solrf"),
    ("{solimp: [0.9, 0.95, 0.001, 0.5, 0.5]}", "power >= 1"),
    ("{friction: -1}", "simulation.mujoco.friction"),
])
def test_bad_mujoco_options_are_config_errors(tmp_path, section, fragment):
    config = tmp_path / "bad.yaml"
    config.write_text(f"study: simulation\nsimulation:\n  engine: mujoco\n  mujoco: {section}\n")
    result = CliRunner().invoke(main, ["validate", str(config)])
    assert result.exit_code == 2, result.output
    assert "bad.yaml" in result.output and fragment in result.output and "Traceback" not in result.output
