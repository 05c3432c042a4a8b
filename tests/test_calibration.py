"""Calibration checks its root: a sign change across the pole delta2 = 1 is no root."""

import pytest

from arcstudy.analysis.calibration import CalibrationError, calibrate_torso_angle, cycle_xi
from arcstudy.model.biped import Biped
from arcstudy.model.params import GaitParams, RobotParams
from arcstudy.studies.calibration import point as calibration
from arcstudy.studies.calibration.options import CalibrationOptions

#: At R = 0.8 delta2 crosses 1 between torso angles 0.15 and 0.2 rad (delta2 - 1 = -1.7e-4, then
#: +7.2e-5): V/(1 - delta2) jumps from about -4e4 to +1.3e5. Over [0.1, 0.3] rad it never equals
#: 16.27, yet it changes sign.
POLE_SEARCH = (0.1, 0.3)


@pytest.mark.slow
def test_a_bracket_across_the_pole_is_no_root():
    robot = RobotParams(radius=0.8)
    with pytest.raises(CalibrationError, match="pole delta2 = 1"):
        calibrate_torso_angle(robot, GaitParams(), 16.27, search=POLE_SEARCH)


def test_past_the_pole_a_real_root_is_still_found_and_checked():
    """Target 3e4 over the same range: the pole bracket is skipped, the root above it is found."""
    robot = RobotParams(radius=0.8)
    torso = calibrate_torso_angle(robot, GaitParams(), 3e4, search=POLE_SEARCH)
    assert torso > 0.2
    assert cycle_xi(Biped(robot), GaitParams(torso_angle=torso)) == pytest.approx(3e4, rel=1e-9)


def test_the_study_names_the_pole_as_calibration_failed():
    row = calibration.run_point(RobotParams(radius=0.8), GaitParams(),
                                CalibrationOptions(search=POLE_SEARCH))["calibration"][0]
    assert row["status"] == "calibration_failed"
    assert "pole delta2 = 1" in row["reason"]


def full_scan_root(robot, gait, target, search=(-0.3, 0.3), samples=25, xtol=1e-12):
    """The scan as first written: every angle of the grid designed, then Brent's method on the
    first sign change that is not the pole (no memo, nothing skipped)."""
    import math

    import numpy as np
    from scipy.optimize import brentq

    from arcstudy.analysis.calibration import _cycle_terms

    biped = Biped(robot)
    angles = np.linspace(search[0], search[1], samples)
    cycles = [_cycle_terms(biped, gait.replace(torso_angle=float(a))) for a in angles]
    values = np.array([V / (1 - d2) if math.isfinite(d2) else math.nan for V, d2 in cycles]) - target
    for k in range(samples - 1):
        fa, fb = values[k], values[k + 1]
        if np.isfinite(fa) and np.isfinite(fb) and fa * fb <= 0 and \
                (1 - cycles[k][1]) * (1 - cycles[k + 1][1]) >= 0:
            return brentq(lambda t: cycle_xi(biped, gait.replace(torso_angle=float(t))) - target,
                          angles[k], angles[k + 1], xtol=xtol)
    return None


@pytest.mark.parametrize("radius, target", [(0.0, 16.27), (0.5, 16.27), (1.3, 16.27), (0.5, 10.0)])
def test_the_scan_that_stops_at_its_first_bracket_finds_the_full_scans_root(radius, target):
    """Designing only as far as the first accepted bracket, and no angle twice, changes no root."""
    from arcstudy.analysis.calibration import calibrate_torso_design
    from arcstudy.control.reference import design_reference
    from arcstudy.studies.common import prepare

    robot, gait = RobotParams(radius=radius), GaitParams()
    torso, biped, path, pm = calibrate_torso_design(robot, gait, target)
    assert torso == full_scan_root(robot, gait, target)
    # and the design handed back is the calibrated gait's own
    fresh = design_reference(Biped(robot), gait.replace(torso_angle=torso))
    assert (path.coeffs == fresh.coeffs).all() and path.th3_i == fresh.th3_i
    assert pm.xi_c == pytest.approx(target, rel=1e-9)
    g = prepare(robot, gait, target)
    assert g.gait.torso_angle == torso and (g.path.coeffs == fresh.coeffs).all() and g.map.xi_c == pm.xi_c
