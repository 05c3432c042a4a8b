"""Profiles of the analytic solution over one step (paper Fig 7)."""

from __future__ import annotations

import math

import numpy as np

from ...model.params import GaitParams, RobotParams
from ..common import PointFailure, base_row, failure_rows, prepare


def run_point(robot: RobotParams, gait: GaitParams, options) -> dict:
    """Rows over th3: ``delta_ss, V, I_sigma, xi`` (on the cycle; NaN without one), K1, K2."""
    try:
        g = prepare(robot, gait, options.calibrate_xi, calibrate_speed=options.calibrate_speed)
    except PointFailure as f:
        return failure_rows("profile", robot, gait, f)
    zd, pm = g.map.zd, g.map
    th3 = np.linspace(g.path.th3_i, g.path.th3_f, options.points)
    xi_start = pm.delta_sigma ** 2 * pm.xi_c if math.isfinite(pm.xi_c) else math.nan
    xi = zd.xi(th3, xi_start)
    rows = []
    base = base_row(g)
    for k, t in enumerate(th3):
        rows.append({**base, "th3": float(t), "delta_ss": float(zd.delta_ss(t)), "V": float(zd.V(t)),
                     "I_sigma": float(zd.I_sigma(t)), "xi": float(xi[k]), "K1": float(zd.K1(t)),
                     "K2": float(zd.K2(t)), "case": pm.case, "status": "ok", "reason": ""})
    return {"profile": rows}
