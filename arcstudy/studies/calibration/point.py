"""Calibration study (paper Table 2): the torso angle at impact that gives a target xi_c."""

from __future__ import annotations

from ...analysis.calibration import CalibrationError, calibrate_torso_angle
from ...analysis.speed import calibrate_torso_for_speed, cycle_speed, speed_target
from ...model.params import GaitParams, RobotParams
from ..common import prepare

SOLVER_SETTINGS = {"root_finder": "scan of 25 angles + brentq", "xtol": 1e-12}


def run_point(robot: RobotParams, gait: GaitParams, options) -> dict:
    """One radius -> one row: ``radius, torso_angle, xi_c, xi_target, case, status``.

    Above the leg length the root found is an unstable cycle (delta2 > 1 with V < 0: a torso
    leaning back); ``case`` says which.
    """
    speed = speed_target(getattr(options, "calibrate_speed", None))
    target = options.xi_c if speed is None else float("nan")
    row = {"radius": robot.radius, "step_angle": gait.step_angle, "xi_target": target,
           "speed_target": float("nan") if speed is None else speed}
    try:
        torso = (calibrate_torso_angle(robot, gait, target, search=tuple(options.search)) if speed is None
                 else calibrate_torso_for_speed(robot, gait, speed, search=tuple(options.search)))
    except CalibrationError as exc:
        row.update(torso_angle=float("nan"), xi_c=float("nan"), case="", speed=float("nan"),
                   status="calibration_failed", reason=str(exc))
        return {"calibration": [row]}
    g = prepare(robot, gait.replace(torso_angle=torso))
    row.update(torso_angle=torso, xi_c=g.map.xi_c, case=g.map.case, delta2=g.map.delta2,
               speed=cycle_speed(g.biped, g.path, g.map), status="ok", reason="")
    return {"calibration": [row]}
