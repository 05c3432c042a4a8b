"""The MFPT in the optimize study: the criterion of the radius decision, and the objective, each
checked against an independent route (Monte Carlo walks of the full simulation)."""

import math

import numpy as np
import pandas as pd
import pytest

from arcstudy.analysis.first_passage import geometric_mfpt
from arcstudy.model.params import GaitParams, RobotParams
from arcstudy.studies.optimize.front import pareto_radii, recommend_radius, weights_of
from arcstudy.sim.hybrid import cycle_start_state
from arcstudy.studies.optimize import point as study
from arcstudy.studies.terrain import point as terrain
from arcstudy.studies.common import prepare
from arcstudy.studies.optimize.tables import OPTIMIZE, gait_overrides
from arcstudy.studies.optimize.options import OptimizeOptions


#: The chain against Monte Carlo: inside the 95 % interval widened by 25 % (the terrain study's
#: acceptance, issue 10). The chain interpolates on its mesh: for the R = 0.5 optimum it gives 7.92
#: steps on 7 x 5 and 8.10 on 13 x 9, against 8.4-9.0 from 300 walks (the walks' streams depend on
#: the gait's parameters), so it sits 5-12 % low, about the interval's half-width.
WIDEN = 1.25


def monte_carlo(g, options, runs: int, max_steps: int, seed: int):
    """The terrain study's Monte Carlo walks of a designed gait from its cycle: (estimate, falls)."""
    sim = terrain.make_simulator(g, options)
    q0, dq0 = cycle_start_state(g.biped, g.path, g.map.xi_c)
    key = terrain.point_key(g.robot, g.gait)
    falls = completed = 0
    for r in range(runs):
        heights = terrain.draw_heights(terrain.run_stream(seed, key, 0, r), options.height_std,
                                       options.distribution, max_steps)
        steps, failure = terrain.walk(sim, q0, dq0, heights)
        completed += steps
        falls += failure != "ok"
    return geometric_mfpt(falls, completed)


def gait_of(row: dict) -> GaitParams:
    overrides = gait_overrides(row)
    overrides["final_slopes"] = tuple(overrides["final_slopes"])
    overrides["friction"] = math.inf if overrides["friction"] is None else overrides["friction"]
    return GaitParams().replace(**overrides)


def test_mfpt_criterion_on_a_made_up_table():
    """The MFPT is a fourth criterion, on a log scale, only with a fourth weight and only where every
    radius has it: R = 0.75, worst on cost and basin but walking 1000 times longer, becomes
    Pareto-optimal and, with the MFPT weighted, the recommendation."""
    rows = pd.DataFrame({"radius": [0.0, 0.25, 0.5, 0.75],
                         "cost_of_transport": [0.006, 0.004, 0.005, 0.03],
                         "delta2": [0.99, 0.99, 0.99, 0.99],
                         "basin_width": [30.0, 40.0, 35.0, 3.0],
                         "mfpt": [2.0, 2.5, 8.0, 2500.0]})
    assert pareto_radii(rows, (1.0, 1.0, 1.0)) == [0.25]  # three weights: the criteria of before
    assert pareto_radii(rows) == pareto_radii(rows, (1.0, 1.0, 1.0, 1.0)) == [0.25, 0.5, 0.75]
    assert recommend_radius(rows, (1.0, 1.0, 1.0))[0] == 0.25
    assert recommend_radius(rows, (1.0, 1.0, 1.0, 3.0))[0] == 0.75
    # log scale: 2.5 -> 8 steps is half a decade, so R = 0.5 beats 0.25 once the MFPT weighs 2
    assert recommend_radius(rows, (1.0, 1.0, 1.0, 2.0))[0] == 0.5
    missing = rows.assign(mfpt=[2.0, np.nan, 8.0, 2500.0])
    assert recommend_radius(missing, (1.0, 1.0, 1.0, 3.0))[0] == 0.25  # judged without the MFPT
    assert weights_of(OptimizeOptions(weights=(1, 2, 3), mfpt={"height_std": 0.01})) == (1.0, 2.0, 3.0, 1.0)
    assert weights_of(OptimizeOptions()) == (1.0, 1.0, 1.0)


def test_objective_mfpt_needs_a_roughness():
    with pytest.raises(ValueError, match="optimize.mfpt"):
        OptimizeOptions(objective="mfpt")


@pytest.fixture(scope="module")
def optimum_with_mfpt():
    """The cost-of-transport optimum at R = 0.5, mu = 0.6, with its MFPT on 10 mm roughness."""
    options = OptimizeOptions(friction=0.6, starts=1, simulate=False, mfpt={"height_std": 0.01})
    robot = RobotParams(radius=0.5)
    out = study.run_point(robot, GaitParams(), options)
    return robot, options, OPTIMIZE.conform(out["optimize"][0])


@pytest.mark.slow
def test_optimum_mfpt_agrees_with_monte_carlo(optimum_with_mfpt):
    """The chain's MFPT of the optimised gait (about 8 steps on 10 mm roughness, D105) lies in the
    95 % interval (widened by WIDEN) of 300 Monte Carlo walks of the full simulation on random ground
    with the same friction (the terrain study's walks: an independent route, no mesh)."""
    robot, options, row = optimum_with_mfpt
    assert row["status"] == "ok"
    assert 1.0 < row["mfpt"] < 1e3 and 0.0 < row["lambda2"] < 1.0
    assert row["height_std"] == 0.01
    g = prepare(robot, gait_of(row))
    assert g.gait.friction == 0.6
    terrain_options = options.mfpt.terrain(options.engine)
    estimate = monte_carlo(g, terrain_options, runs=300, max_steps=200, seed=11)
    assert estimate.falls > 100  # the interval is informative
    assert estimate.low / WIDEN <= row["mfpt"] <= estimate.high * WIDEN, (row["mfpt"], estimate)


@pytest.mark.slow
def test_paper_path_mfpt_is_the_terrain_studys(optimum_with_mfpt):
    """paper_mfpt is the terrain study's chain for the same gait (torso calibrated to xi_c = 16.27,
    no friction limit) and mesh: the two studies are wired to the same gait and ground."""
    robot, options, row = optimum_with_mfpt
    t_options = options.mfpt.terrain(options.engine).model_copy(
        update={"calibrate_xi": 16.27, "height_std": (0.01,), "runs": 1, "max_steps": 1})
    terrain_row = terrain.run_point(robot, GaitParams(), t_options)["terrain"][0]
    assert row["paper_mfpt"] == pytest.approx(terrain_row["mfpt_markov"], rel=1e-9)


@pytest.mark.slow
def test_objective_mfpt_raises_the_mfpt_and_the_chain_agrees_with_monte_carlo():
    """objective: mfpt at R = 0 on 12 mm roughness, the cycle's xi free in [12, 20.54] (the paper's
    16.27 in the middle) and the torso angle free, no friction limit, 8 COBYQA iterations (~1 s
    each, one Markov chain per evaluation; D107). The point foot falls mostly by rocking back, so a
    faster cycle walks longer. The optimum's chain MFPT is not below the start's (the paper's path,
    the solver's start), and lies in the 95 % interval (widened by WIDEN) of 150 Monte Carlo walks
    of the full simulation of the optimised gait (an independent route: no mesh, no interpolation)."""
    robot = RobotParams(radius=0.0)
    options = OptimizeOptions(objective="mfpt", method="COBYQA", free=("torso_angle",), xi_c=(12.0, 20.54),
                              friction=None, delta2_max=0.999, clearance=0.002, starts=1, max_iterations=8,
                              mfpt={"height_std": 0.012})
    row = OPTIMIZE.conform(study.run_point(robot, GaitParams(), options)["optimize"][0])
    assert row["status"] == "ok" and row["sim_checked"], row["reason"]
    assert row["paper_xi_c"] == pytest.approx(16.27, rel=1e-9)
    assert row["mfpt"] >= row["paper_mfpt"]
    assert row["objective_value"] == pytest.approx(-math.log(row["mfpt"]), rel=1e-9)
    g = prepare(robot, gait_of(row))
    assert g.map.xi_c == pytest.approx(row["xi_c"], rel=1e-9)
    estimate = monte_carlo(g, options.mfpt.terrain(options.engine), runs=150, max_steps=300, seed=5)
    print(f"start {row['paper_mfpt']:.4g}, optimum {row['mfpt']:.4g} (xi_c {row['xi_c']:.4g}), "
          f"Monte Carlo {estimate.mfpt:.4g} [{estimate.low:.4g}, {estimate.high:.4g}], {estimate.falls} falls")
    assert estimate.falls >= 50
    assert estimate.low / WIDEN <= row["mfpt"] <= estimate.high * WIDEN
