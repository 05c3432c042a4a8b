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
