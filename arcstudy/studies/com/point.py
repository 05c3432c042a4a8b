"""CoM studies (paper Figs 5–6): CoM path over a step and its velocity across the impact, and the
paper's simple model (rigid legs, arc feet, all the mass at the hip) at the same radius, leg length and
step angle, for Fig. 5's right panel."""

from __future__ import annotations

import numpy as np

from ...analysis.cycle import impact_com_velocities
from ...analysis.poincare import path_quantities
from ...analysis.simple_model import simple_model_step
from ...model.params import GaitParams, RobotParams
from ..common import PointFailure, base_row, failure_rows, prepare


def run_point(robot: RobotParams, gait: GaitParams, options) -> dict:
    """Tables ``com_path`` (x_G, y_G over th3), ``com`` (velocities before/after impact) and
    ``simple_model`` (the simple model's hip path and impact directions, which need no cycle)."""
    try:
        g = prepare(robot, gait, options.calibrate_xi, calibrate_speed=options.calibrate_speed)
    except PointFailure as f:
        return {**failure_rows("com", robot, gait, f), "simple_model": simple_model_rows(robot, gait)}
    base = base_row(g)
    simple = simple_model_rows(robot, gait, base)
    th3 = np.linspace(g.path.th3_i, g.path.th3_f, options.points)
    pq = path_quantities(g.biped, g.path, th3)
    path_rows = [{**base, "th3": float(t), "x_G": float(x), "y_G": float(y), "status": "ok", "reason": ""}
                 for t, x, y in zip(th3, pq["x_G"], pq["y_G"])]
    xi = options.xi if options.xi is not None else g.map.xi_c
    if not np.isfinite(xi):
        return {**failure_rows("com", robot, gait, PointFailure("no_cycle", "no cycle whose xi_c to take the "
                                                                            "impact velocities at: set com.xi")),
                "simple_model": simple}
    pre, post = impact_com_velocities(g.biped, g.path, xi)
    row = {**base, "xi": xi, "vx_pre": pre[0], "vy_pre": pre[1], "vx_post": post[0],
           "vy_post": post[1], "impact_case": g.path.impact.case, "status": "ok", "reason": ""}
    return {"com": [row], "com_path": path_rows, "simple_model": simple}


def simple_model_rows(robot: RobotParams, gait: GaitParams, base: dict | None = None) -> list[dict]:
    """The ``simple_model`` rows: the paper's simple model with the robot's leg length (at impact)
    and foot radius, over the gait's step angle (``analysis.simple_model``); ``base`` the point's
    base columns (the calibrated torso angle), else the gait's."""
    model = simple_model_step(robot.radius, robot.leg_length, gait.step_angle)
    base = {**(base or {"radius": robot.radius, "step_angle": gait.step_angle, "torso_angle": gait.torso_angle,
                        "leg_length": robot.leg_length}), "pre_impact_x": float(model.pre_impact[0]),
            "pre_impact_y": float(model.pre_impact[1]), "post_impact_x": float(model.post_impact[0]),
            "post_impact_y": float(model.post_impact[1]), "status": "ok", "reason": ""}
    return [{**base, "th3": float(t), "x_H": float(x), "y_H": float(y)} for t, x, y in zip(model.th3, model.x, model.y)]
