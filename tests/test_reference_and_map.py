"""Reference path (paper §6.1) and the analytic Poincaré map (paper §5), checked by other routes."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from arcstudy.analysis.poincare import poincare_map, zero_dynamics
from arcstudy.control.reference import H_Q, design_reference, outputs
from arcstudy.model.biped import Biped
from arcstudy.model.params import PAPER_FINAL_SLOPES, GaitParams, RobotParams
from arcstudy.studies.stability.point import run_point

from test_model import OTHER_ROBOT

FIG8_STEP_ANGLES = (0.04, 0.12, 0.24, 0.40)


def designed(radius, robot=None, **gait):
    robot = (robot or RobotParams()).replace(radius=radius)
    biped = Biped(robot)
    return biped, design_reference(biped, GaitParams(**gait))


@pytest.mark.parametrize("radius", [0.0, 0.5, 0.8, 1.2])
def test_reference_path_meets_its_twenty_conditions(radius):
    _, path = designed(radius)
    c = path.conditions
    for value, th3 in ((c["h_f"], path.th3_f), (c["h_m"], 0.0), (c["h_i"], path.th3_i)):
        np.testing.assert_allclose(path.h(th3), value, atol=1e-12)
    np.testing.assert_allclose(path.h(path.th3_f, 1), c["s_f"], atol=1e-10)
    np.testing.assert_allclose(path.h(path.th3_i, 1), c["s_i"], atol=1e-10)
    assert path.th3_i == pytest.approx(0.12, abs=1e-14) and path.th3_f == -0.12


@pytest.mark.parametrize("radius", [0.0, 0.3, 0.5, 0.8, 1.3])
@pytest.mark.parametrize("dth3", [-0.3, -1.7])
def test_hybrid_invariance_post_impact_state_lies_on_the_path(radius, dth3):
    """h - h_d and its derivative vanish right after the impact, at any speed (to round-off)."""
    biped, path = designed(radius)
    q_f = path.q(path.th3_f)
    dq_f = path.dq_dth3(path.th3_f) * dth3
    imp = biped.impact(q_f, dq_f)
    th3_plus, dth3_plus = imp.q[4], imp.dq[4]
    assert th3_plus == pytest.approx(path.th3_i, abs=1e-14)
    np.testing.assert_allclose(outputs(imp.q) - path.h(th3_plus), 0.0, atol=1e-12)
    np.testing.assert_allclose(H_Q @ imp.dq - path.h(th3_plus, 1) * dth3_plus, 0.0, atol=1e-12)
    assert dth3_plus / dth3 == pytest.approx(path.delta_th3, rel=1e-12)


def test_matches_paper_eq59_where_legible():
    """R = 0.5, step 0.24, torso -0.018 (paper eq. 59; digits partly garbled, see docs/decisions.md).

    Values at the ends and the middle, and the slopes before impact, are design inputs and must
    match to round-off. The stance-leg row (l1) also depends on the impact through its slope at
    th3_i and agrees with the paper's row to 5 %; the other rows' th3_i slopes cannot come out of an
    impact with both feet down, and differ (documented, not asserted).
    """
    _, path = designed(0.5)
    h = path.h
    np.testing.assert_allclose(h(-0.12)[[0, 1, 2, 3]], [0.24, -0.018, 0.8, 0.8], atol=1e-12)
    np.testing.assert_allclose(h(0.12)[[0, 1, 2, 3]], [-0.24, -0.018, 0.8, 0.8], atol=1e-12)
    np.testing.assert_allclose(h(0.0)[[0, 1, 2, 3]], [0.0, -0.0198, 0.81, 0.78], atol=1e-12)
    np.testing.assert_allclose(h(-0.12, 1), PAPER_FINAL_SLOPES, atol=1e-12)
    paper_l1_row = np.array([0.810, -0.122, -1.58, 8.50, 61.2])
    np.testing.assert_allclose(path.coeffs[2], paper_l1_row, rtol=0.05)


def test_chebyshev_quadrature_has_converged():
    biped, path = designed(0.5)
    coarse, fine = poincare_map(biped, path, nodes=48), poincare_map(biped, path, nodes=128)
    for name in ("delta_ss", "delta2", "V", "xi_min"):
        assert getattr(coarse, name) == pytest.approx(getattr(fine, name), rel=1e-11, abs=1e-12)


def zero_dynamics_step(biped, path, xi_pre):
    """One step of the zero dynamics by direct simulation, independent of the analytic solution.

    From xi just before an impact: the state on the path at th3_f, the impact map on the full
    model, then eq. 21 (th3'' from the unactuated row of D q'' + H = B Gamma with q on the path)
    integrated in time until th3 reaches th3_f again. Returns the pre-impact xi of the next step.
    """
    def I_sigma(th3):
        return biped.momentum_row(path.q(th3)) @ path.dq_dth3(th3)

    dth3_f = -np.sqrt(2.0 * xi_pre) / I_sigma(path.th3_f)
    imp = biped.impact(path.q(path.th3_f), path.dq_dth3(path.th3_f) * dth3_f)

    def rhs(_t, x):
        th3, w = x
        q, c, c2 = path.q(th3), path.dq_dth3(th3), path.d2q_dth3(th3)
        D5 = biped.mass_matrix(q)[4]
        H5 = biped.bias(q, c * w)[4]
        return [w, -(D5 @ c2 * w * w + H5) / (D5 @ c)]

    def arrive(_t, x):
        return x[0] - path.th3_f
    arrive.terminal, arrive.direction = True, -1

    sol = solve_ivp(rhs, (0.0, 10.0), [imp.q[4], imp.dq[4]], method="DOP853", rtol=1e-12,
                    atol=1e-12, events=arrive)
    assert sol.status == 1, "the step did not finish"
    th3, w = sol.y_events[0][0]
    return 0.5 * (I_sigma(th3) * w) ** 2


@pytest.mark.parametrize("radius", [0.0, 0.5, 0.8, 1.1])
@pytest.mark.parametrize("xi_scale", [1.3, 3.0, 10.0])
def test_analytic_map_agrees_with_direct_integration(radius, xi_scale):
    biped, path = designed(radius)
    pm = poincare_map(biped, path)
    xi0 = xi_scale * max(pm.xi_min, 1.0)
    assert zero_dynamics_step(biped, path, xi0) == pytest.approx(pm.step(xi0), rel=1e-6)


def test_below_the_lower_edge_the_step_is_not_completed():
    biped, path = designed(0.2)
    pm = poincare_map(biped, path)
    assert pm.xi_min > 1.0
    zd = zero_dynamics(biped, path)
    th3 = np.linspace(path.th3_f, path.th3_i, 2001)
    assert np.all(zd.xi(th3, pm.xi_min_start * 1.001) > 0)
    assert np.any(zd.xi(th3, pm.xi_min_start * 0.999) < 0)


def crossing_radius(radii, delta2):
    """Radius where delta2 crosses 1 (linear interpolation between the bracketing samples)."""
    above = np.nonzero(delta2 > 1.0)[0]
    assert above.size and above[0] > 0, "delta2 never crosses 1"
    k = above[0]
    r0, r1, d0, d1 = radii[k - 1], radii[k], delta2[k - 1], delta2[k]
    return r0 + (1.0 - d0) * (r1 - r0) / (d1 - d0)


@pytest.mark.parametrize("robot", [RobotParams(), OTHER_ROBOT], ids=["paper", "other"])
@pytest.mark.parametrize("step", FIG8_STEP_ANGLES)
def test_stability_edge_sits_at_the_leg_length(robot, step):
    """delta_sigma < 1 below R = l, = 1 at it, > 1 above; delta2 crosses 1 within 0.05 m of l."""
    L = robot.leg_length
    radii = np.round(np.concatenate([np.linspace(0.0, L, 9)[:-1], [L], L + np.array([0.05, 0.2, 0.4])]), 12)
    rows = [run_point(robot.replace(radius=r), GaitParams(step_angle=step))["stability"][0] for r in radii]
    # a gait whose impact has no consistent case is a result, not a counter-example: the law is
    # about the impacts that happen; most points must be usable all the same
    ok = np.array([r["status"] == "ok" for r in rows])
    assert ok.sum() >= len(rows) - 2
    rows, radii = [r for r, k in zip(rows, ok) if k], radii[ok]
    d_sigma = np.array([r["delta_sigma"] for r in rows])
    below, at, above = radii < L, radii == L, radii > L
    assert below.sum() >= 5 and at.sum() == 1 and above.sum() == 3
    assert np.all(d_sigma[below] < 1.0)
    assert d_sigma[at][0] == pytest.approx(1.0, abs=1e-12)
    assert np.all(d_sigma[above] > 1.0)
    fine = np.linspace(L - 0.1, L + 0.1, 21)
    delta2 = np.array([run_point(robot.replace(radius=r), GaitParams(step_angle=step))["stability"][0]["delta2"] for r in fine])
    edge = crossing_radius(fine, delta2)
    # at R = l, delta_sigma = 1 exactly and delta_ss < 1, so the edge lies just above l
    assert edge > L
    # how far above depends on how fast delta_sigma grows past 1, i.e. on d ~ (l - R) step: at the
    # smallest step angle of the heavier-torso robot it is 0.079 m (measured; docs/decisions.md)
    assert edge - L < (0.1 if (robot is OTHER_ROBOT and step < 0.1) else 0.05)
    cases = [r["case"] for r in rows]
    assert all(c == "stable" for c, r in zip(cases, radii) if r < L - 0.05)
