"""Limits along the stance, evaluated on the path, against the model's own dynamics at sampled states
(an independent route: q'' from D^-1 (B Gamma - H) and R from the CoM acceleration) and between the
two quadratures."""

import numpy as np
import pytest

from arcstudy.analysis.limits import stance_limits
from arcstudy.model.params import GaitParams, RobotParams
from arcstudy.studies.common import prepare


@pytest.fixture(scope="module", params=[0.0, 0.5])
def gait(request):
    return prepare(RobotParams(radius=request.param), GaitParams(), calibrate_xi=16.27)


def test_torques_and_reaction_reproduce_the_dynamics(gait):
    g = gait
    lim = stance_limits(g.biped, g.path, g.map, g.map.xi_c, points=51)
    for k in (0, 17, 33, 50):
        th3 = lim.th3[k]
        w = -np.sqrt(2 * lim.xi[k]) / g.map.zd.I_sigma(th3)
        q, dq = g.path.q(th3), g.path.dq_dth3(th3) * w
        ddq = g.biped.accelerations(q, dq, lim.torques[:, k])
        # on the path the motion stays on it: q'' = c th3'' + c' th3'^2 with th3'' from the zero dynamics
        np.testing.assert_allclose(ddq[:4] - g.path.d2q_dth3(th3)[:4] * w ** 2,
                                   g.path.dq_dth3(th3)[:4] * ddq[4], atol=1e-6)
        np.testing.assert_allclose(g.biped.ground_reaction(q, dq, ddq), lim.reaction[:, k], rtol=1e-6, atol=1e-6)
        assert lim.power[k] == pytest.approx(dq[:4] @ lim.torques[:, k], rel=1e-12)


def test_chebyshev_and_uniform_grids_agree(gait):
    """Spectral evaluation (the optimiser's) vs 4001-point trapezoid (the energy study's). The
    absolute power has kinks, so its spectral integral converges slowly: 2e-3 relative; maxima
    over 48 nodes miss a peak between them by up to ~5e-3 relative."""
    g = gait
    fine = stance_limits(g.biped, g.path, g.map, g.map.xi_c, points=4001)
    nodes = stance_limits(g.biped, g.path, g.map, g.map.xi_c, grid="chebyshev")
    assert nodes.speed == pytest.approx(fine.speed, rel=1e-6)
    assert nodes.work_net == pytest.approx(fine.work_net, rel=1e-4, abs=1e-4)
    assert nodes.cost_of_transport == pytest.approx(fine.cost_of_transport, rel=2e-3)
    assert nodes.friction_ratio == pytest.approx(fine.friction_ratio, rel=5e-3)
    assert nodes.normal_force == pytest.approx(fine.normal_force, rel=1e-3)
    np.testing.assert_allclose(nodes.max_torques, fine.max_torques, rtol=5e-3)


def test_clearance_is_the_swing_height_in_the_middle_of_the_step(gait):
    g = gait
    lim = stance_limits(g.biped, g.path, g.map, g.map.xi_c)
    th3 = np.linspace(0.8 * g.path.th3_i, 0.8 * g.path.th3_f, 7)
    heights = [g.biped.swing_foot(g.path.q(t))[1] for t in th3]
    assert lim.clearance <= min(heights) + 1e-12
    assert lim.clearance > 0


@pytest.mark.parametrize("radius, torso", [(0.0, -0.0534), (0.5, -0.018)])  # torso: a cycle exists (D12)
def test_stability_rows_carry_the_limit_columns(radius, torso):
    from arcstudy.declare import Table
    from arcstudy.studies.tables import STABILITY_LIMIT_COLUMNS
    from arcstudy.studies.stability.point import run_point
    from arcstudy.studies.stability.tables import STABILITY

    from arcstudy.studies.stability.options import StabilityOptions

    row = run_point(RobotParams(radius=radius), GaitParams(torso_angle=torso),
                    StabilityOptions(limits=True))["stability"][0]
    declared = Table("limits", "", STABILITY_LIMIT_COLUMNS)
    declared.conform({k: row[k] for k in declared.names()} | {"status": row["status"]})
    STABILITY.conform(row)  # and the whole row fits the stability table's declaration
    assert row["impact_modes"] == {"both_stay": "stick/stick", "lift_off": "stick/lift"}[row["impact_case"]]
    assert row["impact_solutions"] == 1
    assert 0 < row["stance_friction"] < row["friction_landing"] and row["clearance"] > 0


def test_stability_names_a_landing_slip():
    """gait.friction = 0.6: the paper's landing foot needs ~0.93, so the impact slips (D51)."""
    from arcstudy.studies.stability.point import run_point

    row = run_point(RobotParams(radius=0.5), GaitParams(friction=0.6))["stability"][0]
    assert row["status"] == "slip" and "landing foot slides" in row["reason"]
    assert row["impact_modes"].startswith("slide/")
