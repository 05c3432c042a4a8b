"""The paper's studies (docs/model.md §7-8) at the level of one point: calibration, basin, energy, CoM."""

import numpy as np
import pytest

from arcstudy.model.params import GaitParams, RobotParams
from arcstudy.studies.basin import point as basin
from arcstudy.studies.calibration import point as calibration
from arcstudy.studies.com import point as com
from arcstudy.studies.energy import point as energy
from arcstudy.studies.profile import point as profile
from arcstudy.studies.basin.options import BasinOptions
from arcstudy.studies.calibration.options import CalibrationOptions
from arcstudy.studies.com.options import ComOptions
from arcstudy.studies.energy.options import EnergyOptions
from arcstudy.studies.profile.options import ProfileOptions

XI_TABLE2 = 16.27
#: Paper Table 2: torso angle at impact [rad] giving xi_c = 16.27 for each foot radius [m].
TABLE2 = {0.0: -0.060, 0.1: -0.051, 0.2: -0.043, 0.3: -0.034, 0.4: -0.026, 0.5: -0.018,
          0.6: -0.011, 0.7: -0.004, 0.8: 0.002}


def calibrate(radius, search=(-0.3, 0.3)):
    opts = CalibrationOptions(xi_c=XI_TABLE2, search=search)
    return calibration.run_point(RobotParams(radius=radius), GaitParams(), opts)["calibration"][0]


def test_calibration_hits_its_target_and_compares_with_table2():
    """Target met to 1e-3; torso angles within 0.007 rad of Table 2 (measured: the paper's
    inertias and th3_i slopes are partly illegible, docs/decisions.md D12), rising with R."""
    rows = [calibrate(r) for r in TABLE2]
    assert all(r["status"] == "ok" for r in rows)
    for r in rows:
        assert r["xi_c"] == pytest.approx(XI_TABLE2, rel=1e-3)
        assert abs(r["torso_angle"] - TABLE2[r["radius"]]) < 0.007
        assert r["case"] == "stable"
    torso = np.array([r["torso_angle"] for r in rows])
    assert np.all(np.diff(torso) > 0)


def test_above_the_leg_length_calibration_finds_an_unstable_cycle():
    row = calibrate(1.2)  # delta2 > 1: a positive fixed point needs V < 0, a torso leaning back
    assert row["status"] == "ok" and row["case"] == "unstable" and row["torso_angle"] > 0
    assert row["xi_c"] == pytest.approx(XI_TABLE2, rel=1e-6)


def test_calibration_failure_is_a_named_result():
    row = calibrate(0.0, search=(-0.01, 0.01))  # Table 2's R = 0 angle is far outside
    assert row["status"] == "calibration_failed" and "no torso angle" in row["reason"]


BASIN_OPTS = BasinOptions(calibrate_xi=XI_TABLE2, grid=25, max_steps=300, check=True, check_margin=0.02)


@pytest.mark.parametrize("radius", [0.0, 0.5])
def test_basin_edges_hold_in_the_full_simulation(radius):
    out = basin.run_point(RobotParams(radius=radius), GaitParams(), BASIN_OPTS)
    edge = out["basin"][0]
    assert edge["xi_min"] < edge["xi_c"] < edge["xi_max"]
    checks = out["basin_checks"]
    assert len(checks) == 4
    for c in checks:
        assert c["agrees"], c
        if c["side"] == "outside":
            assert c["sim_status"] == ("rocked_back" if c["edge"] == "lower" else "lift_off")
    fates = {r["fate"] for r in out["basin_grid"]}
    assert {"converges", "rocks_back", "lifts_off"} <= fates
    inside = [r for r in out["basin_grid"] if edge["xi_min"] < r["xi0"] < edge["xi_max"]]
    assert all(r["fate"] == "converges" for r in inside)


def test_paper_trends_energy_falls_and_basin_widens_with_radius():
    radii = [0.0, 0.25, 0.5, 0.7, 0.75]
    opts = EnergyOptions(calibrate_xi=XI_TABLE2, points=2001)
    work = [energy.run_point(RobotParams(radius=r), GaitParams(), opts)["energy"][0]["work_abs"] for r in radii]
    assert np.all(np.diff(work) < 0), work
    b_opts = BASIN_OPTS.model_copy(update={"check": False})
    width = []
    for r in radii[:-1]:
        e = basin.run_point(RobotParams(radius=r), GaitParams(), b_opts)["basin"][0]
        width.append(e["xi_max"] - e["xi_min"])
    assert np.all(np.diff(width) > 0), width


@pytest.mark.parametrize("radius", [0.0, 0.5, 0.8, 1.1])
def test_the_com_study_writes_the_simple_model_of_fig5(radius):
    """The simple model (rigid legs of the robot's leg length l rolling on arc feet): the hip
    height is R + (l - R) cos(th3) (the arc's centre sits R above the ground, the hip l - R above
    that); rolling without slip advances the contact by R a, so the hip moves R a + 2 (l - R) sin(a/2)
    over the step; the hip comes down into the impact for R < l, is level at R = l and goes up for
    R > l (the paper's contradiction). Written even where the biped has no cycle (R > l)."""
    robot, gait = RobotParams(radius=radius), GaitParams()
    rows = com.run_point(robot, gait, ComOptions(calibrate_xi=XI_TABLE2, xi=XI_TABLE2, points=11))["simple_model"]
    th3 = np.array([r["th3"] for r in rows])
    x, y = np.array([r["x_H"] for r in rows]), np.array([r["y_H"] for r in rows])
    leg, a = robot.leg_length, gait.step_angle
    assert th3[0] == pytest.approx(a / 2) and th3[-1] == pytest.approx(-a / 2)
    np.testing.assert_allclose(y, radius + (leg - radius) * np.cos(th3), rtol=0, atol=1e-12)
    assert x[-1] - x[0] == pytest.approx(radius * a + 2 * (leg - radius) * np.sin(a / 2), abs=1e-12)
    pre = np.array([rows[0]["pre_impact_x"], rows[0]["pre_impact_y"]])
    post = np.array([rows[0]["post_impact_x"], rows[0]["post_impact_y"]])
    assert np.hypot(*pre) == pytest.approx(1.0) and np.hypot(*post) == pytest.approx(1.0)
    assert pre[0] > 0 and post[0] > 0  # walking towards +x
    slope = np.sign(round(leg - radius, 12))
    assert np.sign(round(pre[1], 12)) == -slope and np.sign(round(post[1], 12)) == slope
    # the direction at each end is the path's own tangent there
    np.testing.assert_allclose(pre, (np.array([x[-1] - x[-2], y[-1] - y[-2]]) / np.hypot(x[-1] - x[-2], y[-1] - y[-2])),
                               atol=a / (len(rows) - 1))  # the last chord turns at most one th3 step from it
    assert all(r["status"] == "ok" and r["radius"] == radius for r in rows)


def test_com_and_profile_studies():
    opts = ComOptions(calibrate_xi=XI_TABLE2, xi=XI_TABLE2, points=41)
    for r in (0.0, 0.5, 0.8):
        out = com.run_point(RobotParams(radius=r), GaitParams(), opts)
        row = out["com"][0]
        assert row["vy_pre"] < 0  # the paper's Fig 6: pre-impact CoM velocity always downward
        assert row["vx_pre"] > 0 and row["vx_post"] > 0
        assert len(out["com_path"]) == 41
    prof = profile.run_point(RobotParams(radius=0.5), GaitParams(),
                             ProfileOptions(calibrate_xi=XI_TABLE2, points=41))["profile"]
    xi = np.array([p["xi"] for p in prof])
    assert xi[-1] == pytest.approx(XI_TABLE2, rel=1e-6)  # the cycle ends at xi_c
    assert np.all(xi > 0)
