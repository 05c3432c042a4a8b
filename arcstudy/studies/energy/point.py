"""Energy study (paper Fig 12): actuator work over one cyclic step."""

from __future__ import annotations

import math

from ...analysis.limits import cycle_energy
from ...model.params import GaitParams, RobotParams
from ..common import PointFailure, base_row, failure_rows, prepare

SOLVER_SETTINGS = {"method": "evaluation along the path on the cycle, trapezoid on 4001 th3 points"}


def run_point(robot: RobotParams, gait: GaitParams, options) -> dict:
    """One row: ``work_abs`` (consumed, int |power| dt), ``work_net``, every energy measure's work
    and cost of transport (``cost_of_transport``: ``options.measure``'s), ..."""
    try:
        g = prepare(robot, gait, options.calibrate_xi, calibrate_speed=options.calibrate_speed)
    except PointFailure as f:
        return failure_rows("energy", robot, gait, f)
    pm = g.map
    row = {**base_row(g), "xi_c": pm.xi_c, "case": pm.case}
    if not math.isfinite(pm.xi_c) or pm.xi_c <= pm.xi_min:
        row.update(status="no_cycle" if not math.isfinite(pm.xi_c) else "cycle_not_completed",
                   reason="no cyclic step to measure" if not math.isfinite(pm.xi_c)
                   else f"xi_c = {pm.xi_c:.4g} is below the lower basin edge {pm.xi_min:.4g}")
        return {"energy": [row]}
    row.update(cycle_energy(g.biped, g.path, pm, pm.xi_c, points=options.points, measure=options.measure,
                            actuators=options.actuator_model(), regeneration=options.regeneration))
    row.update(status="ok", reason="")
    return {"energy": [row]}
