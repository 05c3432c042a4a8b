"""Reference paths of degree above 4 (``gait.extra_coefficients``, issue 11): the design conditions,
the hybrid invariance, both simulators and the analytic map at degree 6, the quartic unchanged, the
config errors, and the optimiser with the extra terms free against the quartic's optimum.

The tolerances are the degree-4 tests' own (tests/test_reference_and_map.py, tests/test_fast_sim.py,
tests/test_stability_batch.py): the extra terms change the path, not the numerics that check it.
"""

import math

import numpy as np
import pytest

from arcstudy.analysis.optimize import GaitProblem, Limits, optimize_gait, violation
from arcstudy.analysis.poincare import poincare_map
from arcstudy.control.reference import H_Q, design_reference, extra_terms, outputs
from arcstudy.model.biped import Biped
from arcstudy.model.params import MAX_PATH_DEGREE, GaitParams, RobotParams
from arcstudy.sim.hybrid import Simulator, cycle_start_state, simulator_class
from arcstudy.studies.common import prepare
from arcstudy.sweep import ConfigError, parse_config

from test_fast_sim import perturbed_start
from test_reference_and_map import zero_dynamics_step

FastSimulator = simulator_class("fast")


def random_extra(seed, n=2, scale=(0.02, 0.01, 0.005, 0.01)):
    """4 x n extra coefficients of a few mm / cents of a radian: a visibly different path that
    still walks (the bounds of analysis.optimize.EXTRA_BOUNDS are ten times these)."""
    rng = np.random.default_rng(seed)
    return (np.asarray(scale)[:, None] * rng.standard_normal((4, n))).tolist()


def calibrated(radius, extra):
    return prepare(RobotParams(radius=radius), GaitParams(extra_coefficients=extra), calibrate_xi=16.27)


@pytest.mark.parametrize("radius", [0.0, 0.5, 1.2])
@pytest.mark.parametrize("seed", [1, 2])
def test_degree_6_path_meets_the_twenty_conditions_and_the_impact_lands_on_it(radius, seed):
    """Values and slopes at th3_f and th3_i and the value at 0 to 1e-12 (the conditions come from the
    impact, which the extra terms cannot move: they vanish with their slope at th3_f), and the
    post-impact state on the path at two speeds, as tests/test_reference_and_map.py at degree 4."""
    biped = Biped(RobotParams(radius=radius))
    path = design_reference(biped, GaitParams(extra_coefficients=random_extra(seed)))
    quartic = design_reference(biped, GaitParams())
    assert path.coeffs.shape == (4, 7) and path.degree == 6
    assert np.max(np.abs(path.h(0.5 * path.th3_f) - quartic.h(0.5 * quartic.th3_f))) > 1e-3  # it differs
    c = path.conditions
    for value, th3 in ((c["h_f"], path.th3_f), (c["h_m"], 0.0), (c["h_i"], path.th3_i)):
        np.testing.assert_allclose(path.h(th3), value, rtol=0, atol=1e-12)
    np.testing.assert_allclose(path.h(path.th3_f, 1), c["s_f"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(path.h(path.th3_i, 1), c["s_i"], rtol=0, atol=1e-12)
    for key in c:  # the same 20 numbers as the quartic's
        np.testing.assert_array_equal(c[key], quartic.conditions[key])
    for dth3 in (-0.3, -1.7):
        imp = biped.impact(path.q(path.th3_f), path.dq_dth3(path.th3_f) * dth3)
        assert imp.q[4] == pytest.approx(path.th3_i, abs=1e-14)
        np.testing.assert_allclose(outputs(imp.q) - path.h(imp.q[4]), 0.0, atol=1e-12)
        np.testing.assert_allclose(H_Q @ imp.dq - path.h(imp.q[4], 1) * imp.dq[4], 0.0, atol=1e-12)


def test_extra_basis_vanishes_where_it_must_and_is_unit_sized():
    """Every B_k at the largest degree: zero with its slope at both ends, zero at th3 = 0, and
    |B_k| <= ~1 over the step (B_0 exactly 1 at its peak on a symmetric step)."""
    n = MAX_PATH_DEGREE - 4
    terms = extra_terms(-0.12, 0.12, n)
    for k in range(n):
        b = np.polynomial.Polynomial(terms[k])
        for th3 in (-0.12, 0.12):
            assert abs(b(th3)) < 1e-13 and abs(b.deriv()(th3)) < 1e-12
        assert b(0.0) == 0.0
        th3 = np.linspace(-0.12, 0.12, 4001)
        peak = np.max(np.abs(b(th3)))
        assert 0.2 < peak <= 1.0 + 1e-6, (k, peak)
    assert np.max(np.abs(np.polynomial.Polynomial(terms[0])(np.linspace(-0.12, 0.12, 40001)))) == \
        pytest.approx(1.0, abs=1e-6)


def test_degree_4_is_todays_quartic_bitwise():
    """No extra terms (or four empty lists) is the 5 x 5 solve of the 20 conditions, bit for bit: every
    degree-4 table stays what it was."""
    biped = Biped(RobotParams(radius=0.5))
    for gait in (GaitParams(), GaitParams(extra_coefficients=[[], [], [], []])):
        assert gait == GaitParams() and gait.degree == 4
        path = design_reference(biped, gait)
        c = path.conditions
        rows = []
        for t, slope in ((path.th3_f, False), (path.th3_f, True), (0.0, False), (path.th3_i, False),
                         (path.th3_i, True)):
            t = np.float64(t)
            rows.append([0.0, 1.0, 2.0 * t, 3.0 * t ** 2, 4.0 * t ** 3] if slope else
                        [1.0, t, t ** 2, t ** 3, t ** 4])
        want = np.linalg.solve(np.array(rows), np.vstack([c["h_f"], c["s_f"], c["h_m"], c["h_i"], c["s_i"]])).T
        assert path.coeffs.shape == (4, 5)
        np.testing.assert_array_equal(path.coeffs, want)
    # zero extra terms at degree 6: the same path (to round-off, it is a longer sum)
    zero = design_reference(biped, GaitParams(extra_coefficients=[[0.0, 0.0]] * 4))
    th3 = np.linspace(zero.th3_f, zero.th3_i, 101)
    np.testing.assert_allclose(zero.h(th3), design_reference(biped, GaitParams()).h(th3), rtol=0, atol=1e-15)


@pytest.mark.parametrize("degree", [5, 6, 8])
def test_compiled_closed_loop_is_the_reference_one_at_any_degree(degree):
    """The kernel's generic Horner (value, slope, curvature) against numpy's powers, through the
    whole closed loop, off the path (tests/test_fast_sim.py's tolerance)."""
    g = calibrated(0.5, random_extra(3, degree - 4))
    assert g.path.degree == degree
    q0, dq0 = perturbed_start(g)
    x = np.concatenate([q0, dq0])
    fast = FastSimulator(g.biped, g.path)
    ref = Simulator(g.biped, g.path, engine="reference")
    np.testing.assert_allclose(fast.rhs(0.0, x), ref.rhs(0.0, x), rtol=1e-11, atol=1e-9)


@pytest.mark.slow
def test_compiled_and_reference_engines_agree_step_by_step_at_degree_6():
    """5 steps from a perturbed start, as the degree-4 test: xi, durations, origins to 1e-8."""
    g = calibrated(0.5, random_extra(1))
    q0, dq0 = perturbed_start(g)
    fast = FastSimulator(g.biped, g.path, sample_rate=0.0).run(q0, dq0, 5, record=False)
    ref = Simulator(g.biped, g.path, engine="reference", sample_rate=0.0).run(q0, dq0, 5, record=False)
    assert fast.status == ref.status == "ok", (fast.reason, ref.reason)
    assert [s.impact_case for s in fast.steps] == [s.impact_case for s in ref.steps]
    np.testing.assert_allclose([s.xi_pre for s in fast.steps], [s.xi_pre for s in ref.steps], rtol=1e-8)
    np.testing.assert_allclose([s.duration for s in fast.steps], [s.duration for s in ref.steps], rtol=1e-8)
    np.testing.assert_allclose([s.x_origin for s in fast.steps], [s.x_origin for s in ref.steps],
                               rtol=1e-8, atol=1e-10)
    assert max(s.tracking_error for s in fast.steps[1:]) < 1e-10


@pytest.mark.parametrize("radius", [0.0, 0.5])
def test_analytic_map_agrees_with_the_full_simulation_at_degree_6(radius):
    """20 simulated steps from 10 % above the cycle: xi_{k+1} = delta2 xi_k + V to 1e-6, the
    deviation shrinks as delta2^k; and the map against a direct integration of the zero dynamics
    (both as tests/test_fast_sim.py and tests/test_reference_and_map.py at degree 4)."""
    g = calibrated(radius, random_extra(1))
    assert g.path.degree == 6 and g.map.case == "stable"
    q0, dq0 = cycle_start_state(g.biped, g.path, 1.1 * g.map.xi_c)
    res = FastSimulator(g.biped, g.path, sample_rate=0.0).run(q0, dq0, 20, record=False)
    assert res.status == "ok", res.reason
    xi = np.array([r.xi_pre for r in res.steps])
    np.testing.assert_allclose(xi[1:], g.map.step(xi[:-1]), rtol=1e-6)
    deviation = np.abs(xi - g.map.xi_c)
    assert deviation[-1] == pytest.approx(deviation[1] * g.map.delta2 ** 18, rel=1e-3)
    pm = poincare_map(g.biped, g.path)
    for scale in (1.3, 3.0):
        xi0 = scale * max(pm.xi_min, 1.0)
        assert zero_dynamics_step(g.biped, g.path, xi0) == pytest.approx(pm.step(xi0), rel=1e-6)


@pytest.mark.parametrize("gait, key, expected", [
    ({"extra_coefficients": [[0.01, 0.0]] * 3}, "gait.extra_coefficients", "expected 4 lists"),
    ({"extra_coefficients": [[0.01], [0.0, 0.1], [0.0], [0.0]]}, "gait.extra_coefficients", "equal length"),
    ({"extra_coefficients": [[0.0] * 5] * 4}, "gait.extra_coefficients", "path degree <= 8"),
    ({"extra_coefficients": [["a"], [0.0], [0.0], [0.0]]}, "gait.extra_coefficients[0][0]", "valid number"),
    ({"extra_coefficients": 0.1}, "gait.extra_coefficients", "should be a list"),
])
def test_bad_extra_coefficients_are_config_errors(gait, key, expected):
    with pytest.raises(ConfigError) as err:
        parse_config({"name": "x", "study": "stability", "gait": gait}, "bad.yaml")
    assert err.value.key == key and expected in err.value.message
    assert str(err.value).startswith(f"bad.yaml: {key}: ")


@pytest.mark.parametrize("options, expected", [
    ({"free": ["extra_coefficients"]}, "got degree 4"),
    ({"degree": 6}, "and 4 without"),
    ({"free": ["extra_coefficients"], "degree": 9}, "less than or equal to 8"),
])
def test_optimize_degree_errors(options, expected):
    with pytest.raises(ConfigError) as err:
        parse_config({"name": "x", "study": "optimize", "optimize": options}, "bad.yaml")
    assert expected in str(err.value) and str(err.value).startswith("bad.yaml: optimize")


def test_the_degree_6_study_config_is_valid():
    from pathlib import Path

    from arcstudy.sweep import load_config

    config = load_config(Path(__file__).parents[1] / "configs" / "studies" / "radius-choice-paper-degree6.yaml")
    assert config.options.degree == 6 and "extra_coefficients" in config.options.free


def test_library_refuses_a_bad_degree_too():
    with pytest.raises(ValueError, match="equal length"):
        GaitParams(extra_coefficients=[[0.1], [0.1, 0.2], [0.1], [0.1]])
    with pytest.raises(ValueError, match="path degree in 5"):
        GaitProblem(RobotParams(), GaitParams(), ("extra_coefficients",), "cost_of_transport", Limits(), degree=4)


def test_batched_stability_rows_at_mixed_degrees():
    """stability_batch pads a batch's paths to its largest degree: the map's coefficients equal the
    per-point route's to 1e-9 relative, as tests/test_stability_batch.py asks at degree 4."""
    from arcstudy.studies.stability.point import run_point
    from arcstudy.studies.stability.batch import stability_batch

    points = [(RobotParams(radius=r), GaitParams(extra_coefficients=e))
              for r in (0.0, 0.5, 1.0) for e in ([], random_extra(4), random_extra(5, 4))]
    cases = set()
    for (robot, gait), got in zip(points, stability_batch(points)):
        want = run_point(robot, gait)["stability"][0]
        assert (got["status"], got.get("case")) == (want["status"], want.get("case"))
        cases.add(want.get("case"))
        for key in ("th3_i", "delta_th3", "delta2", "V", "xi_min", "I_sigma_f"):
            if key in want:
                assert got[key] == pytest.approx(want[key], rel=1e-9, abs=1e-12), key
    assert "stable" in cases


# --- the optimiser ------------------------------------------------------------------------------

#: Limits the paper's path meets at R = 0.5 (tests/test_optimize.py's NO_SLIP).
NO_SLIP = Limits(friction=math.inf, delta2_max=0.999, clearance=0.002)


@pytest.fixture(scope="module")
def quartic_and_sextic():
    """The quartic optimum (final slopes free) and the degree-6 one from the same start, the
    paper's design: at degree 6 that start is the paper's path with zero extra terms."""
    paper = prepare(RobotParams(radius=0.5), GaitParams(), calibrate_xi=16.27)
    quartic = GaitProblem(paper.robot, paper.gait, ("final_slopes",), "cost_of_transport", NO_SLIP)
    sextic = GaitProblem(paper.robot, paper.gait, ("final_slopes", "extra_coefficients"),
                         "cost_of_transport", NO_SLIP, degree=6)
    return (quartic, optimize_gait(quartic, starts=2)), (sextic, optimize_gait(sextic, starts=2))


@pytest.mark.slow
def test_degree_6_optimum_is_never_worse_than_the_quartic_one(quartic_and_sextic):
    """The quartic's optimum is a degree-6 design (zero extra terms, same impact): the degree-6
    optimum from the same starts is at most the quartic's (to the solver's feasibility tolerance,
    relative), and it is a different path."""
    (q_problem, q), (s_problem, s) = quartic_and_sextic
    assert q.feasible and s.feasible
    assert s.gait.degree == 6 and q.gait.degree == 4
    # the quartic optimum, written as a degree-6 design, evaluates to the same objective
    as_sextic = q.gait.replace(extra_coefficients=[[0.0, 0.0]] * 4)
    z = s_problem.scale([*as_sextic.final_slopes, *np.zeros(8)])
    ev = s_problem.evaluate(z)
    assert violation(ev) <= 1e-5 and ev.objective == pytest.approx(q.objective, rel=1e-9)
    assert s.objective <= q.objective * (1 + 1e-5)
    assert any(abs(c) > 1e-4 for row in s.gait.extra_coefficients for c in row)


@pytest.mark.slow
def test_degree_6_optimum_passes_the_full_order_check_and_round_trips():
    """The study's check (20 simulated steps, map to 1e-6, every limit at every sample) on the
    degree-6 optimum, and ``gait_overrides`` of its row designs the same path."""
    from arcstudy.studies.optimize import point as study
    from arcstudy.studies.optimize.options import OptimizeOptions

    options = OptimizeOptions(free=("final_slopes", "extra_coefficients"), degree=6, friction=None,
                              delta2_max=0.999, clearance=0.002, starts=2)
    out = study.run_point(RobotParams(radius=0.5), GaitParams(), options)
    row = out["optimize"][0]
    assert row["status"] == "ok" and row["reason"] == "", row["reason"]
    assert row["sim_checked"] and row["sim_map_error"] < 1e-6 and row["degree"] == 6
    assert math.isnan(row["extra_h1_3"]) and not math.isnan(row["extra_l2_2"])
    overrides = study.gait_overrides(row)
    assert np.shape(overrides["extra_coefficients"]) == (4, 2)
    gait = GaitParams(**{**overrides, "final_slopes": tuple(overrides["final_slopes"]), "friction": math.inf})
    again = prepare(RobotParams(radius=0.5), gait)
    assert again.path.degree == 6
    assert again.map.delta2 == pytest.approx(row["delta2"], rel=1e-12)
    assert again.map.xi_c == pytest.approx(row["xi_c"], rel=1e-9)


@pytest.mark.parametrize("friction", [math.inf, 0.6])
def test_gradient_of_the_extra_terms_and_the_descent_constraint_matches_finite_differences(friction):
    """tests/test_optimize.py's check at degree 6, at a design with extra terms (so the descent
    constraint's highest point moves): the solver's forward differences against a fourth-order
    central difference, to the same bounds."""
    from test_optimize import central

    paper = prepare(RobotParams(radius=0.5), GaitParams(extra_coefficients=random_extra(1)), calibrate_xi=16.27)
    problem = GaitProblem(paper.robot, paper.gait, ("final_slopes", "extra_coefficients"), "cost_of_transport",
                          Limits(friction=friction), degree=6)
    z = problem.z0
    assert "descent" in problem.evaluate(z).groups
    grad, J_eq, J_in = problem.derivatives(z)
    forward = np.vstack([grad[None, :], J_eq, J_in])
    reference = np.column_stack([central(problem, z, j, 1e-4) for j in range(z.size)])
    # rows that no variable moves (the swing foot's clearance at th3 = 0, where the mid-step
    # conditions fix the configuration) are compared on an absolute 1e-4: a forward difference of
    # step 1e-7 of an O(1) value with ~1e-14 of round-off (the design's solves) reads ~1e-7 there
    scale = np.maximum(np.max(np.abs(reference), axis=1, keepdims=True), 1e-4)
    error = np.abs(forward - reference) / scale
    assert np.max(error[0]) < 1e-4
    assert np.median(error) < 1e-5 and np.max(error) < 1e-2
    descent = [2 + k for k, g in enumerate(problem.evaluate(z).groups) if g == "descent"]
    assert np.max(error[descent]) < 1e-3  # the moving samples of the descent constraint are smooth
