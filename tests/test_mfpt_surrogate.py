"""The smooth surrogate chain of the MFPT (issue 20): its pieces against the analytic map they
generalise, its smoothness in the gait's parameters, and the decision made from a front."""

import math

import numpy as np
import pandas as pd
import pytest

from arcstudy.analysis.mfpt_surrogate import StepModel, surrogate_mfpt
from arcstudy.control.reference import design_reference
from arcstudy.model.params import GaitParams, RobotParams
from arcstudy.studies.common import prepare
from arcstudy.studies.optimize.front import decision


@pytest.fixture(scope="module", params=[0.0, 0.5])
def gait(request):
    return prepare(RobotParams(radius=request.param), GaitParams(), calibrate_xi=16.27)


def test_level_landing_is_the_analytic_map(gait):
    """Landing on level ground the pieces are the map's: the touchdown at th3_f, the impact's
    delta_sigma^2 and th3_i, the stance's xi_c and its lower basin edge."""
    g, pm = gait, gait.map
    m = StepModel(g.biped, g.path)
    assert float(m.touchdown(0.0)) == pytest.approx(g.path.th3_f, abs=1e-6)
    D, th3_new, ok, _ = m.impact(0.0)
    assert ok and D == pytest.approx(pm.delta_sigma ** 2, rel=1e-6)
    assert th3_new == pytest.approx(g.path.th3_i, abs=1e-6)
    start = pm.delta_sigma ** 2 * pm.xi_c
    assert float(m.propagate(g.path.th3_i, start, g.path.th3_f)) == pytest.approx(pm.xi_c, rel=1e-5)
    assert float(m.critical_start(g.path.th3_i, g.path.th3_f)) / pm.delta_sigma ** 2 == pytest.approx(pm.xi_min, rel=1e-4)
    # a step up trips where the simulator arms the touchdown: the foot's height at th3 = 0
    assert m.trip_height == pytest.approx(float(g.biped.swing_foot(g.path.q(0.0))[1]), rel=1e-6)


@pytest.mark.slow
def test_agrees_with_monte_carlo_of_the_full_simulation():
    """The paper's path at R = 0 on sigma = 2 cm (it rocks back, trips, lifts off: MFPT ~4): the
    surrogate lies in the Monte Carlo's 95 % interval widened by 25 % (the front's own check)."""
    from arcstudy.studies.optimize.front import MC_WIDEN, monte_carlo
    from arcstudy.studies.optimize.options import RequireOptions

    g = prepare(RobotParams(radius=0.0), GaitParams(), calibrate_xi=16.27)
    mc = monte_carlo(g, 0.02, 200, 100, seed=3, terrain=RequireOptions(mfpt=10.0, height_std=0.02).terrain())
    chain = surrogate_mfpt(g.biped, g.path, g.map.xi_c, 0.02).mfpt
    assert mc["mc_falls"] > 150
    assert (1 - MC_WIDEN) * mc["mfpt_mc_low"] <= chain <= (1 + MC_WIDEN) * mc["mfpt_mc_high"]


@pytest.mark.slow
def test_smooth_in_the_gait_parameters():
    """Forward differences agree with central ones at two step sizes (what a gradient-based
    optimiser needs; the landed chain is piecewise constant at these steps)."""
    robot = RobotParams(radius=0.5)
    base = prepare(robot, GaitParams(), calibrate_xi=16.27)

    def log_mfpt(extension):
        gait = base.gait.replace(stance_extension=extension)
        g = prepare(robot, gait)
        return math.log(surrogate_mfpt(g.biped, g.path, base.map.xi_c, 0.015).mfpt)

    x0 = base.gait.stance_extension
    f0 = log_mfpt(x0)
    for h in (1e-5, 1e-6):
        forward = (log_mfpt(x0 + h) - f0) / h
        central = (log_mfpt(x0 + h) - log_mfpt(x0 - h)) / (2 * h)
        assert forward == pytest.approx(central, rel=2e-2, abs=1e-3)
        assert abs(central) > 0.1  # it does move


@pytest.mark.slow
def test_rougher_ground_falls_sooner(gait):
    g = gait
    values = [surrogate_mfpt(g.biped, g.path, g.map.xi_c, s).mfpt for s in (0.008, 0.01, 0.015, 0.02)]
    assert all(a > b for a, b in zip(values, values[1:]))
    assert values[-1] >= 1.0


def test_decision_picks_the_cheapest_radius_that_meets_it():
    """Made-up front: R = 0.5 is cheapest at N = 10; at N = 100 its Monte Carlo contradicts the chain
    (upper end x 1.25 below N), so R = 0.25 is chosen; at N = 1000 nothing is ok."""
    rows = []
    for r, costs, mc_high in ((0.25, (0.05, 0.06, None), (50, 400, None)), (0.5, (0.04, 0.05, 0.07), (60, 40, 900))):
        for n, c, hi in zip((10.0, 100.0, 1000.0), costs, mc_high):
            rows.append({"radius": r, "required_mfpt": n, "height_std": 0.01, "energy_measure": "positive_work",
                         "status": "ok" if c is not None else "infeasible",
                         "cost_of_transport": c if c is not None else math.nan,
                         "mfpt_markov": n * 1.01 if c is not None else math.nan,
                         "mfpt_mc": math.nan, "mfpt_mc_high": hi if hi is not None else math.nan})
    rows[-1]["mfpt_markov"] = 500.0  # R = 0.5 at N = 1000: the chain says it falls short
    table = decision(pd.DataFrame(rows)).set_index("required_mfpt")
    assert table.loc[10.0, "radius"] == 0.5 and table.loc[10.0, "runner_up_radius"] == 0.25
    assert table.loc[100.0, "radius"] == 0.25 and table.loc[100.0, "feasible_radii"] == 1
    assert np.isnan(table.loc[1000.0, "radius"]) and table.loc[1000.0, "feasible_radii"] == 0
    assert "R=0.25: infeasible" in table.loc[1000.0, "costs"]
    # an optimum within the optimiser's own feasibility tolerance (0.23 % of N) meets N; 1 % short does not
    rows[3]["mfpt_markov"] = 9.988  # R = 0.5, N = 10
    assert decision(pd.DataFrame(rows)).set_index("required_mfpt").loc[10.0, "radius"] == 0.5
    rows[3]["mfpt_markov"] = 9.9
    assert decision(pd.DataFrame(rows)).set_index("required_mfpt").loc[10.0, "radius"] == 0.25


def test_decision_sentence_names_the_choice_and_where_it_changes():
    from arcstudy.report.figures.optimize import decision_sentence

    table = pd.DataFrame({"required_mfpt": [10.0, 100.0, 1000.0], "height_std": 0.01,
                          "radius": [0.5, 0.5, 0.75], "cost_of_transport": [0.03, 0.04, 0.08]})
    text = decision_sentence(table, "this kind")
    assert text.startswith("For a robot of this kind that must walk 100 steps")
    assert "choose R = 0.5 m (cost of transport 0.04)" in text and "above (at 1000 steps: R = 0.75 m" in text


def test_decision_sentence_says_when_no_radius_meets_any_requirement():
    from arcstudy.report.figures.optimize import decision_sentence

    table = pd.DataFrame({"required_mfpt": [10.0, 100.0], "height_std": 0.01, "radius": [np.nan, np.nan],
                          "cost_of_transport": [np.nan, np.nan]})
    text = decision_sentence(table, "this kind")
    assert text.startswith("For a robot of this kind, no foot radius meets any requirement from 10 to 100 steps")
    assert "nan" not in text and "choose" not in text


def test_design_path_with_stick_landing_is_what_the_optimiser_sees():
    """The optimiser designs with a held landing; the surrogate at mu = inf agrees on such a path."""
    g = prepare(RobotParams(radius=0.5), GaitParams(), calibrate_xi=16.27)
    path = design_reference(g.biped, g.gait, landing=("stick",))
    a = surrogate_mfpt(g.biped, path, g.map.xi_c, 0.015).mfpt
    b = surrogate_mfpt(g.biped, g.path, g.map.xi_c, 0.015).mfpt
    assert a == pytest.approx(b, rel=1e-6)


def test_transient_reaction_after_an_off_nominal_impact_is_the_full_simulations():
    """Landing off the level the path was designed for leaves tracking errors whose decay pushes
    the ground reaction far from the path's (the lift-offs and slips Monte Carlo sees). The
    surrogate's reaction (the path's plus the closed-loop outputs' accelerations through the
    reaction's gain) against the full-order simulation from the same impact, sampled at 2 kHz over
    the first 0.1 s."""
    from arcstudy.sim.hybrid import simulator_class

    g = prepare(RobotParams(radius=0.5), GaitParams(), calibrate_xi=16.27)
    m = StepModel(g.biped, g.path)
    sim = simulator_class("fast")(g.biped, g.path, sample_rate=2000.0)
    weight = g.biped.total_mass * g.biped.robot.gravity
    swing = 0.0
    for h in (-0.012, 0.012):
        t_td = float(m.touchdown(h))
        rate = math.sqrt(2.0 * g.map.xi_c) / abs(float(m._I(t_td)))  # th3' before the impact
        imp = g.biped.impact(g.path.q(t_td), -rate * g.path.dq_dth3(t_td), landing=("stick",))
        traj = sim.run(imp.q, imp.dq, 1, record=True, ground=[0.0]).trajectory
        t = traj["t"] - traj["t"][0]
        window = t <= 0.1
        pieces = np.array([m.landing(h)])
        predicted = m.transient_reaction(pieces, np.array([g.map.xi_c]), t[window])[0, 0]
        simulated = np.stack([traj["reaction_x"][window], traj["reaction_y"][window]], axis=1)
        # to 6 % of M g (the terms of the errors' own size that the surrogate leaves out), where
        # the reaction swings by more than half of it
        assert np.max(np.abs(predicted - simulated)) < 0.06 * weight
        swing = max(swing, float(np.ptp(simulated[:, 1])))
    assert swing > 0.5 * weight  # the transient is large: the test can tell it from the path's


@pytest.mark.parametrize("radius, height", [(0.0, -0.016), (0.0, -0.008), (0.0, 0.008), (0.0, 0.015),
                                            (0.5, -0.008), (0.5, 0.008), (0.5, 0.015)])
def test_start_xi_after_an_off_nominal_impact_is_the_full_simulations(radius, height):
    """After a landing off the level the tracking transient moves the stance's xi (a step down
    lowers it: the rocking back Monte Carlo sees at R = 0). The surrogate's start xi (``start_xi``:
    the errors' first-order effect on gravity's moment arm, on the time per th3 and, with R > 0,
    through the rolling contact) against the full-order simulation from the same impact: its xi
    0.2 s later (the transient is over, 8 / omega = 0.16 s) taken back along the zero dynamics to
    th3+, the start that the chain should use. Within 25 % of the transient's effect, which is
    0.5-4 % of xi (the moment arm alone, before D400, was 72-83 % short)."""
    from arcstudy.sim.hybrid import simulator_class

    g = prepare(RobotParams(radius=radius), GaitParams(), calibrate_xi=16.27)
    m = StepModel(g.biped, g.path)
    sim = simulator_class("fast")(g.biped, g.path, sample_rate=2000.0)
    pieces = m.landings([height])
    th3_new = pieces[0, 1]
    for xi_pre in (14.0, 20.0):
        t_td = float(m.touchdown(height))
        rate = math.sqrt(2.0 * xi_pre) / abs(float(m._I(t_td)))
        imp = g.biped.impact(g.path.q(t_td), -rate * g.path.dq_dth3(t_td), landing=("stick",))
        traj = sim.run(imp.q, imp.dq, 1, record=True, ground=[0.0]).trajectory
        k = int(np.searchsorted(traj["t"] - traj["t"][0], 0.2))
        assert k < traj["t"].size - 1  # the step lasts beyond the transient
        names = ("l1", "l2", "th1", "th2", "th3")
        q = np.array([traj["q_" + n][k] for n in names])
        dq = np.array([traj["dq_" + n][k] for n in names])
        xi_then = 0.5 * float(g.biped.momentum_row(q) @ dq) ** 2
        on_path = m.start_xi(pieces, np.array([xi_pre]), False)[0, 0]  # the impact's momentum only
        gain = math.exp(2.0 * float(m._G(q[4]) - m._G(th3_new)))       # d xi(th3) / d xi(th3+)
        simulated = on_path + (xi_then - float(m.propagate(th3_new, on_path, q[4]))) / gain
        predicted = m.start_xi(pieces, np.array([xi_pre]), True)[0, 0]
        assert abs(simulated - on_path) > 0.005 * xi_pre  # the transient matters here
        assert abs(predicted - simulated) < 0.25 * abs(simulated - on_path), (predicted, simulated, on_path)


@pytest.mark.slow
def test_smooth_where_the_transient_decides():
    """At R = 0.5 on sigma = 12 mm the transient's lift-offs cut the MFPT (what the stance=False
    chain does not see); the MFPT stays smooth there: forward differences agree with central ones
    at two step sizes."""
    robot = RobotParams(radius=0.5)
    base = prepare(robot, GaitParams(), calibrate_xi=16.27)

    def log_mfpt(extension, stance=True):
        g = prepare(robot, base.gait.replace(stance_extension=extension))
        return math.log(surrogate_mfpt(g.biped, g.path, base.map.xi_c, 0.012, stance=stance).mfpt)

    x0 = base.gait.stance_extension
    f0 = log_mfpt(x0)
    assert f0 < log_mfpt(x0, stance=False) - 0.2  # the transient is active here
    for h in (1e-6, 1e-7):  # the optimiser steps 1e-7 of a range; its curvature is large here
        forward = (log_mfpt(x0 + h) - f0) / h
        central = (log_mfpt(x0 + h) - log_mfpt(x0 - h)) / (2 * h)
        assert forward == pytest.approx(central, rel=2e-2, abs=1e-3)
        assert abs(central) > 0.1


@pytest.mark.parametrize("radius, height", [(0.0, -0.01), (0.5, -0.01), (0.75, -0.02), (0.2, -0.015), (0.2, -0.01)])
def test_reaction_just_after_the_impact_is_the_simulators(radius, height):
    """At t = 0 the surrogate's reaction is the closed loop's at the post-impact state (quadratic in
    the rate, ``StepModel.start_reaction``): the value the simulator checks at the step's first
    instant (D330), here after one landing on ``height`` from the cycle (-170 N at R = 0.75, 2 cm:
    a lift-off at once; +46 N at R = 0, 1 cm; at R = 0.2 the narrow window of drops that lift off,
    D332: -34 N at 1.5 cm, +19 N at 1 cm), by the batched route the chain uses (``landings``)."""
    from arcstudy.sim.hybrid import Simulator, cycle_start_state

    g = prepare(RobotParams(radius=radius), GaitParams(), calibrate_xi=16.27)
    m = StepModel(g.biped, g.path)
    q0, dq0 = cycle_start_state(g.biped, g.path, g.map.xi_c)
    sim = Simulator(g.biped, g.path, engine="fast", sample_rate=0.0)
    landed = sim.run(q0, dq0, 1, record=False, ground=[height])
    x = np.concatenate(landed.final_state)
    simulated = sim.closed_loop(x[:5], x[5:])[2]
    predicted = m.transient_reaction(m.landings([height]), np.array([landed.steps[0].xi_pre]),
                                     np.array([0.0]))[0, 0, 0]
    weight = g.biped.total_mass * g.biped.robot.gravity
    assert np.max(np.abs(predicted - simulated)) < 1e-4 * weight, (predicted, simulated)


def test_touchdown_is_where_the_foot_comes_down_to_the_ground():
    """The touchdown's th3 (Newton's method on the foot-height spline) puts the model's own swing
    foot at the landing height, across the landable range, trip height and lowest landing included."""
    g = prepare(RobotParams(radius=0.5), GaitParams(), calibrate_xi=16.27)
    m = StepModel(g.biped, g.path)
    heights = np.linspace(m.lowest_landing + 1e-4, m.trip_height, 9)
    th3 = np.asarray(m.touchdown(heights))
    foot = np.array([float(g.biped.swing_foot(g.path.q(float(t)))[1]) for t in th3])
    # the spline's own error on 121 samples (~2e-8 m); the inverse spline it replaces was 0.19 mm off
    assert np.max(np.abs(foot - heights)) < 1e-6
    assert np.all(np.diff(th3) > 0)  # higher ground is met earlier in the step (th3 falls along it)
    # at the lowest landing the slope is 0: every height at or below it lands at its th3, and one
    # just above lands next to it (a Newton step unguarded there went anywhere on the branch)
    low = np.asarray(m.touchdown(np.array([m.lowest_landing - 0.01, m.lowest_landing, m.lowest_landing + 1e-9])))
    assert low[0] == low[1] and 0.0 <= low[2] - low[1] < 1e-3
    assert float(g.biped.swing_foot(g.path.q(float(low[1])))[1]) == pytest.approx(m.lowest_landing, abs=1e-6)


def test_area_share_is_the_interpolants_area():
    """The share of a rectangle where the piecewise-linear interpolant (two triangles) is positive,
    in closed form, against counting a fine grid of points in it (also with a weight linear across
    it); and it moves continuously as the values cross zero (no 0/1 switch)."""
    from arcstudy.analysis.mfpt_surrogate import _area_positive

    rng = np.random.default_rng(4)
    s, t = np.meshgrid(np.linspace(0, 1, 401), np.linspace(0, 1, 401), indexing="ij")
    for _ in range(20):
        a, b, c, d = rng.standard_normal(4)
        lower = s + t <= 1  # triangle (a at 0,0; b at 1,0; c at 0,1) and (d at 1,1; b; c)
        f = np.where(lower, a + (b - a) * s + (c - a) * t, d + (c - d) * (1 - s) + (b - d) * (1 - t))
        closed = float(_area_positive(np.array([[a, c], [b, d]]))[0, 0])
        assert closed == pytest.approx(np.mean(f > 0), abs=5e-3)
        # weighted along the first axis by 1 + kappa (2 s - 1): a density that changes across it
        kappa = rng.uniform(-1.0, 1.0)
        weight = 1.0 + kappa * (2.0 * s - 1.0)
        weighted = float(_area_positive(np.array([[a, c], [b, d]]), kappa)[0, 0])
        assert weighted == pytest.approx(np.sum(weight * (f > 0)) / np.sum(weight), abs=5e-3)
    shifts = np.linspace(-1.0, 1.0, 401)
    shares = np.array([float(_area_positive(np.array([[0.3, -0.2], [0.1, -0.4]]) + x)[0, 0]) for x in shifts])
    assert shares[0] == 0.0 and shares[-1] == 1.0
    assert np.max(np.abs(np.diff(shares))) < 0.02  # continuous: no step as a corner crosses zero


def test_crest_is_the_maximum_of_a_smooth_function_and_continuous():
    """The crest of samples of a smooth curve is its maximum to the interpolation's accuracy,
    and as the curve slides past the samples it moves without the jumps of a parabola's vertex."""
    from arcstudy.analysis.mfpt_surrogate import _crest

    u = np.linspace(0.0, 1.0, 21)
    shifts = np.linspace(0.3, 0.7, 801)
    values = np.array([-np.cosh(4.0 * (u - c)) for c in shifts])  # maximum -1 at u = c
    crest = _crest(values)
    assert np.max(np.abs(crest + 1.0)) < 1e-4
    # smooth as the curve slides: second differences 1.2e-7 (a parabola's vertex: steps of 2e-6)
    assert np.max(np.abs(np.diff(crest, 2))) < 5e-7
    # an end sample that is the best: the end value (nothing to refine outside the samples)
    assert float(_crest(np.array([3.0, 2.0, 0.5, -1.0]))) == 3.0
    assert float(_crest(np.array([-np.inf, -np.inf, 1.0, 0.5]))) == 1.0


@pytest.mark.parametrize("radius, friction", [(0.0, math.inf), (0.2, math.inf), (0.75, 0.4)])
def test_landings_at_once_are_the_landing_at_each_height(radius, friction):
    """``StepModel.landings`` (the batched impact map and single-support terms over many heights,
    what the chain uses at each of its heights) is ``landing`` height by height, to round-off, over
    every height a step can land on, NaN rows where the held impact has no admissible mode."""
    g = prepare(RobotParams(radius=radius), GaitParams(), calibrate_xi=16.27)
    m = StepModel(g.biped, g.path, friction)
    heights = np.linspace(max(m.lowest_landing, -0.04), m.trip_height, 31)
    batch = m.landings(heights)
    for h, row in zip(heights, batch):
        one = np.array(m.landing(float(h)), float)
        assert (row[2] > 0) == (one[2] > 0)
        scale = np.maximum(np.abs(np.nan_to_num(one)), 1.0)
        np.testing.assert_array_less(np.abs(np.nan_to_num(row - one)), 1e-11 * scale)
        assert np.array_equal(np.isnan(row), np.isnan(one))


def test_hat_weights_are_the_hats_probability_per_interval():
    """A state at height node j stands for the landing heights its hat function gathers: the weight
    of each finer interval is the integral of hat x normal density over it (closed form), here
    against adaptive quadrature, normalised per node, and zero outside the admissible window."""
    from scipy.integrate import quad
    from scipy.stats import norm

    from arcstudy.analysis.mfpt_surrogate import TRANSIENT_REFINE, _hat_weights, _transient_heights

    std = 0.01
    heights = std * np.linspace(-4.0, 4.0, 9)
    fine = _transient_heights(heights)
    bottom, top = -0.025, 0.03  # a cut inside the grid on the low side, the grid's top edge above
    weights = _hat_weights(fine, heights, std, bottom, top)
    spacing = heights[1] - heights[0]
    for j in (0, 1, 2, 4, 7):
        def integrand(h, node=heights[j]):
            return max(0.0, 1.0 - abs(h - node) / spacing) * norm.pdf(h, scale=std)
        pieces = np.array([quad(integrand, max(a, bottom), min(b, top))[0] if min(b, top) > max(a, bottom) else 0.0
                           for a, b in zip(fine[:-1], fine[1:])])
        expected = pieces / pieces.sum() if pieces.sum() > 0 else pieces  # node 0: wholly below the cut
        np.testing.assert_allclose(weights[j], expected, atol=1e-9)
    assert np.all(weights[:, fine[1:] <= bottom] == 0.0) and np.all(weights[0] == 0.0)
    assert np.sum(weights[4] > 0) == 2 * TRANSIENT_REFINE  # the hat's support: two cells


def test_default_grid_converges_where_the_tail_decides():
    """R = 0 on sigma = 8 mm: rare rock-backs after deep landings decide the MFPT (~37 steps; Monte
    Carlo 34 [26, 45] in 50 walks, bench.json). The default grid is measured against the same model
    on a grid 7 x finer in xi, 2 x in height and 5/4 x in the landing heights per cell (the model's
    own limit there to 1 %: 121 x 33 nodes move it by < 1 %). A grid fixed in xi around xi_c gave
    0.36 of it (13.5, D401); the default now 0.91 (D430). R = 0.5 on sigma = 1 cm: 1.00."""
    from arcstudy.analysis import mfpt_surrogate as ms

    for radius, std, lowest in ((0.0, 0.008, 0.85), (0.5, 0.010, 0.95)):
        g = prepare(RobotParams(radius=radius), GaitParams(), calibrate_xi=16.27)
        default = surrogate_mfpt(g.biped, g.path, g.map.xi_c, std).mfpt
        refine, ms.TRANSIENT_REFINE = ms.TRANSIENT_REFINE, 5
        try:
            fine = surrogate_mfpt(g.biped, g.path, g.map.xi_c, std, xi_nodes=121, height_nodes=17).mfpt
        finally:
            ms.TRANSIENT_REFINE = refine
        assert lowest * fine <= default <= 1.05 * fine, (radius, default, fine)


def test_step_model_is_reused_only_for_the_same_gait():
    """``step_model`` reuses a gait's model (the same robot, path and friction, by value) and builds
    another when any of them changes; the MFPT from a reused model is the fresh model's, exactly."""
    from arcstudy.analysis.mfpt_surrogate import step_model

    g = prepare(RobotParams(radius=0.5), GaitParams(), calibrate_xi=16.27)
    first = step_model(g.biped, g.path)
    assert step_model(g.biped, g.path) is first
    assert step_model(g.biped, g.path, 0.6) is not first
    other = prepare(RobotParams(radius=0.5), GaitParams().replace(stance_extension=GaitParams().stance_extension + 1e-3))
    assert step_model(other.biped, other.path) is not first
    reused = surrogate_mfpt(g.biped, g.path, g.map.xi_c, 0.01).mfpt
    fresh = surrogate_mfpt(g.biped, g.path, g.map.xi_c, 0.01, model=StepModel(g.biped, g.path)).mfpt
    assert reused == fresh


def test_the_finding_says_a_front_the_optimiser_left_short_is_not_settled():
    """Front rows that ran out of iterations (D471) are named in the decision's finding, with their
    violations, so "no radius meets it" does not read as a result; a front without them says nothing."""
    from arcstudy.report.figures.optimize import radius_fronts_finding

    decision_table = pd.DataFrame({"required_mfpt": [10.0], "height_std": 0.01, "radius": [np.nan],
                                   "cost_of_transport": [np.nan], "costs": ["R=0.5: not_converged"]})
    front = pd.DataFrame({"radius": [0.25, 0.5], "required_mfpt": [10.0, 10.0],
                          "status": ["infeasible", "not_converged"], "max_violation": [0.5, 0.004],
                          "reason": ["no feasible design found", "the solver stopped at its 30-iteration cap"]})
    manifest = {"name": "made-up", "study": "optimize"}
    text = radius_fronts_finding({"decision": decision_table, "optimize_front": front}, manifest)
    assert "This is not settled: at 1 of 2 front points the optimiser stopped at its iteration cap" in text
    assert "0.004" in text
    front["status"] = "infeasible"
    assert "not settled" not in radius_fronts_finding({"decision": decision_table, "optimize_front": front}, manifest)
    # met points whose trust region did not converge (D491): their costs are upper bounds, and it says so
    front["status"], front["converged"] = "ok", [True, False]
    text = radius_fronts_finding({"decision": decision_table, "optimize_front": front}, manifest)
    assert "At 1 of 2 met front points the optimiser's trust region had not converged" in text
    front["converged"] = True
    assert "trust region" not in radius_fronts_finding({"decision": decision_table, "optimize_front": front}, manifest)


def test_holding_heights_need_not_hold_level_ground():
    """The landing heights whose impact holds are where the friction ratio stays below mu (D490):
    for a ratio linear in the height, the edge is (mu - a) / b in closed form, on either side of
    level ground; where level ground itself slips the interval is still there, not empty."""
    from arcstudy.analysis.mfpt_surrogate import _admissible_range

    nodes = np.linspace(-0.02, 0.02, 7)
    for a in (0.55, 0.6 + 1e-4, 0.62):  # level ground holds, just slips, slips
        edge = (0.6 - a) / 4.0  # ratio a + 4 h: heights below the edge hold
        bottom, top = _admissible_range(nodes, a + 4.0 * nodes, 0.6, -0.02, 0.02)
        assert bottom == -0.02 and top == pytest.approx(edge, abs=1e-12)
    assert _admissible_range(nodes, 0.7 + 0 * nodes, 0.6, -0.02, 0.02) == (0.0, 0.0)  # no height holds


def test_mfpt_is_continuous_where_level_ground_reaches_the_friction_cone():
    """Lowering the friction coefficient through the value where the cycle's own landing reaches the
    cone: fewer landings hold, so the MFPT falls (monotone), and smoothly, down to 1 step where no
    height holds. Before D490 it dropped from 1.27 to 1 at once (0.6 % below that value): an empty
    range of holding heights, a plateau without a gradient that the optimiser sat on (R = 0.25)."""
    from arcstudy.analysis.mfpt_surrogate import step_model

    g = prepare(RobotParams(radius=0.5), GaitParams(), calibrate_xi=16.27)
    ratio = step_model(g.biped, g.path).landing(0.0)[3]  # |Ix| / Iy of the level landing
    mfpt = np.array([surrogate_mfpt(g.biped, g.path, g.map.xi_c, 0.01, friction=ratio * f).mfpt
                     for f in np.linspace(1.004, 0.98, 13)])
    assert np.all(np.diff(mfpt) <= 1e-12) and mfpt[0] > 1.4
    assert np.max(-np.diff(mfpt)) < 0.1, mfpt  # steps of 0.2 % in mu: no jump
