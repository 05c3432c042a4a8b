"""Calibration study (paper Table 2): the torso angle at impact that gives a target xi_c."""

from __future__ import annotations

from ..analysis.calibration import CalibrationError, calibrate_torso_angle, cycle_xi
from ..model.biped import Biped
from ..model.params import GaitParams, RobotParams

SOLVER_SETTINGS = {"root_finder": "scan of 25 angles + brentq", "xtol": 1e-12}


def run_point(robot: RobotParams, gait: GaitParams, options) -> dict:
    """One radius -> one row: ``radius, torso_angle, xi_c, xi_target, status``."""
    target = options.xi_c
    row = {"radius": robot.radius, "step_angle": gait.step_angle, "xi_target": target}
    try:
        torso = calibrate_torso_angle(robot, gait, target, search=tuple(options.search))
    except CalibrationError as exc:
        row.update(torso_angle=float("nan"), xi_c=float("nan"), status="calibration_failed",
                   reason=str(exc))
        return {"calibration": [row]}
    xi_c = cycle_xi(Biped(robot), gait.replace(torso_angle=torso))
    row.update(torso_angle=torso, xi_c=xi_c, status="ok", reason="")
    return {"calibration": [row]}
