"""Gait optimisation: derivatives against finite differences, KKT at the solution, determinism,
the paper's path as a feasible start, and the optimum against the full-order simulation."""

import math

import numpy as np
import pytest

from arcstudy.analysis.optimize import GaitProblem, Limits, optimize_gait, violation
from arcstudy.model.params import GaitParams, RobotParams
from arcstudy.studies.optimize import point as study
from arcstudy.studies.common import prepare
from arcstudy.studies.optimize.tables import OPTIMIZE, OPTIMIZE_PATH
from arcstudy.studies.optimize.options import OptimizeOptions

FREE = ("final_slopes", "stance_extension", "swing_retraction", "torso_mid_ratio", "torso_angle")
#: Limits the paper's path meets (its clearance is ~2.6 mm, its delta2 0.946 at R = 0.5).
NO_SLIP = Limits(friction=math.inf, delta2_max=0.999, clearance=0.002)


@pytest.fixture(scope="module")
def paper_gait():
    return prepare(RobotParams(radius=0.5), GaitParams(), calibrate_xi=16.27)


def central(problem, z, j, h):
    """Fourth-order central difference of (objective, eq, ineq) along scaled variable j."""
    def at(step):
        zz = z.copy()
        zz[j] += step
        ev = problem.evaluate(zz)
        return np.concatenate([[ev.objective], ev.eq, ev.ineq])
    return (-at(2 * h) + 8 * at(h) - 8 * at(-h) + at(-2 * h)) / (12 * h)


@pytest.mark.parametrize("friction", [math.inf, 0.6])
def test_gradient_matches_finite_differences(paper_gait, friction):
    """The solver's forward differences (step 1e-7) against a fourth-order central difference
    (step 1e-4, truncation ~1e-12): they agree to 1e-4 of each row's scale (forward-difference
    truncation h f''/2 and round-off eps/h ~ 1e-9 relative; the rest is the kinks of max/abs)."""
    limits = Limits(friction=friction)
    problem = GaitProblem(paper_gait.robot, paper_gait.gait, FREE, "cost_of_transport", limits)
    z = problem.z0
    grad, J_eq, J_in = problem.derivatives(z)
    forward = np.vstack([grad[None, :], J_eq, J_in])
    reference = np.column_stack([central(problem, z, j, 1e-4) for j in range(z.size)])
    scale = np.maximum(np.max(np.abs(reference), axis=1, keepdims=True), 1e-8)
    error = np.abs(forward - reference) / scale
    assert np.max(error[0]) < 1e-4  # the objective's gradient
    assert np.median(error) < 1e-5 and np.max(error) < 1e-2


def test_small_problem_converges_with_small_kkt_residual(paper_gait):
    problem = GaitProblem(paper_gait.robot, paper_gait.gait, ("stance_extension", "torso_angle"),
                          "cost_of_transport", NO_SLIP)
    res = optimize_gait(problem, starts=1, max_iterations=60)
    assert res.feasible and res.converged
    assert res.kkt_residual < 1e-3
    assert abs(problem.evaluate(problem.scale(list(res.values.values()))).eq[0]) < 1e-6


def test_deterministic_for_a_seed(paper_gait):
    def run(seed):
        problem = GaitProblem(paper_gait.robot, paper_gait.gait, FREE, "cost_of_transport", Limits())
        return optimize_gait(problem, starts=2, seed=seed, max_iterations=4)
    a, b, c = run(3), run(3), run(4)
    assert a.values == b.values and a.starts == b.starts
    assert a.starts[1] != c.starts[1]  # another seed, another perturbed start


# The same rule at each radius: make test-fast checks it at the point foot and at 0.5 m (the two
# quickest, ~17 s together on a loaded host), the full suite at all four (0.25 and 0.75: ~32 s more).
@pytest.mark.parametrize("radius", [0.0, pytest.param(0.25, marks=pytest.mark.slow), 0.5,
                                    pytest.param(0.75, marks=pytest.mark.slow)])
def test_paper_path_is_a_feasible_start_and_the_optimum_is_no_worse(radius):
    """mu = inf and limits the paper's path meets (D54): the optimum cannot cost more."""
    paper_gait = prepare(RobotParams(radius=radius), GaitParams(), calibrate_xi=16.27)
    problem = GaitProblem(paper_gait.robot, paper_gait.gait, FREE, "cost_of_transport", NO_SLIP)
    start = problem.evaluate(problem.z0)
    assert violation(start) <= 1e-9
    res = optimize_gait(problem, starts=1, max_iterations=40)
    assert res.feasible and res.objective <= start.objective


@pytest.mark.parametrize("radius", [0.0, 0.5])  # the trailing foot lifts / slides (D51)
@pytest.mark.slow
def test_optimum_passes_the_full_order_check_under_friction(radius):
    """mu = 0.6: the paper's path needs ~0.9 at the landing foot; the optimum respects 0.6, and its
    20 simulated steps agree with the map and respect every limit at every sample."""
    options = OptimizeOptions(starts=1, max_iterations=60)
    tables = study.run_point(RobotParams(radius=radius), GaitParams(), options)
    row = tables["optimize"][0]
    OPTIMIZE.conform(row)
    for r in tables["optimize_path"]:
        OPTIMIZE_PATH.conform(r)
    assert row["status"] == "ok" and row["reason"] == ""
    assert row["paper_friction_landing"] > 0.6 and not row["paper_feasible"]
    assert "impact_friction" in row["paper_violations"]
    assert row["sim_checked"] and row["sim_steps"] == 20 and row["sim_map_error"] <= 1e-6
    assert row["sim_max_friction"] <= 0.6 and row["friction_landing"] <= 0.6
    assert row["sim_min_normal_force"] >= 0.1 and row["sim_min_clearance"] >= 0.01
    assert row["xi_c"] == pytest.approx(16.27, rel=1e-6)
    assert row["impact_modes"].startswith("stick/")
    # the overrides describe the same gait: designing it again gives the same cycle
    again = prepare(RobotParams(radius=radius), GaitParams(**{
        **study.gait_overrides(row), "final_slopes": tuple(study.gait_overrides(row)["final_slopes"]),
        "friction": 0.6}))
    assert again.map.xi_c == pytest.approx(row["xi_c"], rel=1e-9)
    # energy balance of the optimised cycle (D17): the net actuator work per step is the kinetic
    # energy the impact removes (which is what makes its small cost of transport credible)
    from arcstudy.analysis.limits import stance_limits
    from arcstudy.control.reference import state_on_path

    lim = stance_limits(again.biped, again.path, again.map, again.map.xi_c, points=4001)
    imp = again.biped.impact(*state_on_path(again.biped, again.path, again.path.th3_f, again.map.xi_c),
                             friction=0.6)
    assert lim.work_net == pytest.approx(imp.kinetic_before - imp.kinetic_after, rel=1e-4)
    assert lim.work_abs >= lim.work_net > 0


def test_pareto_and_recommendation_on_a_made_up_table():
    """Hand-made rows: R = 0.5 is beaten by 0.25 on everything; delta2 ties within 1e-3 do not
    decide; equal weights pick the radius best on the other two."""
    import pandas as pd

    from arcstudy.studies.optimize.front import pareto_radii, recommend_radius

    rows = pd.DataFrame({"radius": [0.0, 0.25, 0.5, 0.75],
                         "cost_of_transport": [0.006, 0.004, 0.005, 0.002],
                         "delta2": [0.99, 0.99 - 1e-7, 0.99, 0.99 + 1e-7],
                         "basin_width": [30.0, 40.0, 35.0, 3.0]})
    assert pareto_radii(rows) == [0.25, 0.75]
    best, scores = recommend_radius(rows, (1.0, 1.0, 1.0))
    assert best == 0.25
    assert recommend_radius(rows, (1.0, 0.0, 0.0))[0] == 0.75
    assert scores[0.5] > scores[0.25]


@pytest.mark.parametrize("objective, tol", [("torque_squared", 1e-4), ("cost_of_transport", 1e-3)])
@pytest.mark.slow
def test_objectives_reach_a_kkt_point(paper_gait, objective, tol):
    """int sum Gamma^2 dt is smooth: KKT holds to the differences' accuracy. The cost of transport
    is optimised with |power| smoothed by 0.02 W (D53): KKT to 1e-3 of the scaled problem."""
    problem = GaitProblem(paper_gait.robot, paper_gait.gait, FREE, objective, NO_SLIP)
    res = optimize_gait(problem, starts=1, max_iterations=100)
    assert res.feasible and res.converged
    assert res.kkt_residual < tol


def test_cli_writes_the_optimum_as_gait_overrides_another_study_reproduces(tmp_path):
    """optimize row -> `arcstudy gait` YAML -> a simulation config: the simulated cycle is the
    optimum's (xi_c, impact modes)."""
    import pandas as pd
    import yaml
    from click.testing import CliRunner

    from arcstudy.cli import main

    options = OptimizeOptions(starts=1, max_iterations=30, simulate=False, friction=None, clearance=0.002,
                              delta2_max=0.999, objective="total_power")
    row = study.run_point(RobotParams(radius=0.5), GaitParams(), options)["optimize"][0]
    table = tmp_path / "optimize.parquet"
    pd.DataFrame([{**row, "point": 0}]).to_parquet(table)
    result = CliRunner().invoke(main, ["gait", str(table), "--point", "0"])
    assert result.exit_code == 0, result.output
    section = yaml.safe_load(result.output)["gait"]
    assert section["friction"] is None
    config = {"study": "simulation", "robot": {"radius": 0.5}, "gait": section,
              "simulation": {"calibrate_xi": None, "steps": 3, "sample_rate": 0.0}}
    (tmp_path / "sim.yaml").write_text(yaml.safe_dump(config))
    out = CliRunner().invoke(main, ["sweep", str(tmp_path / "sim.yaml"), "--out", str(tmp_path / "out"),
                                    "--quiet", "--workers", "1"])
    assert out.exit_code == 0, out.output
    sim = pd.read_parquet(tmp_path / "out" / "sim" / "simulation.parquet")
    assert (sim["status"] == "ok").all()
    np.testing.assert_allclose(sim["xi_sim"], row["xi_c"], rtol=1e-8)
    bad = CliRunner().invoke(main, ["gait", str(table), "--point", "7"])
    assert bad.exit_code == 2 and "has no point 7" in bad.output


@pytest.mark.slow
def test_torque_speed_and_xi_range_limits_hold_at_the_optimum():
    """Every optional limit at once: torques per joint, a speed range and a xi_c range (xi_pre is
    then a variable). The re-measured optimum (4001 points) respects each one."""
    options = OptimizeOptions(starts=1, max_iterations=80, friction=None, clearance=0.002, objective="total_power",
                              delta2_max=0.999, torque_max=(200.0, 30.0, 10.0, 10.0),
                              speed=(0.30, 0.34), xi_c=(12.0, 20.0), simulate=True, steps=5)
    row = study.run_point(RobotParams(radius=0.5), GaitParams(), options)["optimize"][0]
    assert row["status"] == "ok", row["reason"]
    assert row["reason"] == "" and row["sim_checked"]
    # the paper's knee needs ~225 N: its path violates the torque limit
    assert "torque" in row["paper_violations"]
    assert row["max_torque_knee1"] <= 200.0 and row["max_torque_hip1"] <= 10.0
    assert 0.30 <= row["speed"] <= 0.34
    assert 12.0 - 1e-4 <= row["xi_c"] <= 20.0 + 1e-4
