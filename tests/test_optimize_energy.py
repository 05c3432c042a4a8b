"""The optimiser on the physical energy measures (issue 20): its default objective, the optimum
against the paper's path and against the full-order simulation, and the measures' gradients."""

import numpy as np
import pytest

from arcstudy.analysis.optimize import GaitProblem, Limits
from arcstudy.model.params import GaitParams, RobotParams
from arcstudy.studies.optimize import point as study
from arcstudy.studies.common import prepare
from arcstudy.studies.optimize.tables import OPTIMIZE
from arcstudy.studies.optimize.options import OptimizeOptions
from arcstudy.studies.options import ActuatorOptions

FREE = ("final_slopes", "stance_extension", "swing_retraction", "torso_mid_ratio", "torso_angle")


def test_default_objective_is_physical():
    assert OptimizeOptions().resolved_objective == "positive_work"
    assert OptimizeOptions(actuators=ActuatorOptions()).resolved_objective == "electrical"
    assert OptimizeOptions(objective="cost_of_transport").resolved_objective == "total_power"
    assert OptimizeOptions(objective="delta2").energy_measure == "positive_work"


@pytest.mark.slow
@pytest.mark.parametrize("radius", [0.0, 0.25, 0.5, 0.75])
def test_optimum_is_cheaper_than_the_paper_path_and_the_simulation_agrees(radius):
    """mu = 0.6: each optimum's positive work is no more than the paper path's (which violates the
    limits: the optimiser does not need it feasible to beat it); its per-actuator absolute work is
    what one simulated step of it does, to 1e-3."""
    options = OptimizeOptions(starts=1, max_iterations=100, steps=3)
    row = study.run_point(RobotParams(radius=radius), GaitParams(), options)["optimize"][0]
    OPTIMIZE.conform(row)
    assert row["status"] == "ok", row["reason"]
    assert row["objective"] == "positive_work" and row["energy_measure"] == "positive_work"
    assert row["cost_of_transport"] == row["cot_positive_work"]
    assert row["cot_positive_work"] <= row["paper_cot_positive_work"]
    assert row["sim_work_actuator_abs"] == pytest.approx(row["work_actuator_abs"], rel=1e-3)
    for prefix in ("", "paper_"):
        assert row[prefix + "work_actuator_abs"] >= row[prefix + "work_total_power"]
        per_joint = sum(row[f"{prefix}work_positive_{j}"] for j in ("knee1", "knee2", "hip1", "hip2"))
        assert per_joint == pytest.approx(row[prefix + "work_positive"], rel=1e-12)


@pytest.mark.slow
@pytest.mark.parametrize("objective", ["positive_work", "electrical", "actuator_abs"])
def test_energy_objectives_have_consistent_gradients(objective):
    """The smoothed measures are smooth: forward differences at the solver's step agree with a
    central difference at two step sizes."""
    g = prepare(RobotParams(radius=0.5), GaitParams(), calibrate_xi=16.27)
    problem = GaitProblem(g.robot, g.gait, FREE, objective, Limits(), actuators=ActuatorOptions().to_model())
    z = problem.z0
    grad = problem.derivatives(z)[0]

    def central(h):
        out = np.empty(z.size)
        for j in range(z.size):
            up, down = z.copy(), z.copy()
            up[j] += h
            down[j] -= h
            out[j] = (problem.objective(up) - problem.objective(down)) / (2 * h)
        return out
    scale = np.max(np.abs(grad))
    for h in (1e-4, 1e-5):
        assert np.max(np.abs(grad - central(h))) < 1e-3 * scale
