"""CoM studies (paper Figs 5–6): CoM path over a step and its velocity across the impact."""

from __future__ import annotations

import numpy as np

from ...analysis.cycle import impact_com_velocities
from ...analysis.poincare import path_quantities
from ...model.params import GaitParams, RobotParams
from ..common import PointFailure, base_row, failure_rows, prepare


def run_point(robot: RobotParams, gait: GaitParams, options) -> dict:
    """Tables ``com_path`` (x_G, y_G over th3) and ``com`` (velocities before/after impact)."""
    try:
        g = prepare(robot, gait, options.calibrate_xi, calibrate_speed=options.calibrate_speed)
    except PointFailure as f:
        return failure_rows("com", robot, gait, f)
    base = base_row(g)
    th3 = np.linspace(g.path.th3_i, g.path.th3_f, options.points)
    pq = path_quantities(g.biped, g.path, th3)
    path_rows = [{**base, "th3": float(t), "x_G": float(x), "y_G": float(y), "status": "ok", "reason": ""}
                 for t, x, y in zip(th3, pq["x_G"], pq["y_G"])]
    xi = options.xi if options.xi is not None else g.map.xi_c
    if not np.isfinite(xi):
        return failure_rows("com", robot, gait, PointFailure("no_cycle", "no cycle whose xi_c to take the "
                                                                         "impact velocities at: set com.xi"))
    pre, post = impact_com_velocities(g.biped, g.path, xi)
    row = {**base, "xi": xi, "vx_pre": pre[0], "vy_pre": pre[1], "vx_post": post[0],
           "vy_post": post[1], "impact_case": g.path.impact.case, "status": "ok", "reason": ""}
    return {"com": [row], "com_path": path_rows}
