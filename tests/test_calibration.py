"""Calibration checks its root: a sign change across the pole delta2 = 1 is no root."""

import pytest

from arcstudy.analysis.calibration import CalibrationError, calibrate_torso_angle, cycle_xi
from arcstudy.model.biped import Biped
from arcstudy.model.params import GaitParams, RobotParams
from arcstudy.studies import calibration
from arcstudy.sweep.options import CalibrationOptions

#: At R = 0.8 delta2 crosses 1 between torso angles 0.15 and 0.2 rad (delta2 - 1 = -1.7e-4, then
#: +7.2e-5): V/(1 - delta2) jumps from about -4e4 to +1.3e5. Over [0.1, 0.3] rad it never equals
#: 16.27, yet it changes sign.
POLE_SEARCH = (0.1, 0.3)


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
