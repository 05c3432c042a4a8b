"""Basin of attraction (paper Fig 10): the edges from the analytic map, a grid of starts, and
full simulations on both sides of each edge."""

from __future__ import annotations

import math

import numpy as np

from ...analysis.cycle import path_profile, upper_edge
from ...model.params import GaitParams, RobotParams
from ...sim.hybrid import cycle_start_state, simulator_class
from ..common import PointFailure, base_row, failure_rows, prepare, require_walkable_cycle
from ..control import closed_loop_fate, closed_loop_lower_edge, closed_loop_upper_edge, step_controller

SOLVER_SETTINGS = {"upper_edge": "min over 401 th3 points of the affine ground-reaction bound"}


def iterate_map(pm, xi0: float, xi_max: float, max_steps: int, tol: float = 1e-6):
    """Fate of a pre-impact xi under the analytic map: (fate, steps, final xi)."""
    xi = xi0
    for k in range(max_steps):
        if xi <= pm.xi_min:
            return "rocks_back", k, xi
        if xi >= xi_max:
            return "lifts_off", k, xi
        if math.isfinite(pm.xi_c) and abs(xi - pm.xi_c) <= tol * pm.xi_c:
            return "converges", k, xi
        xi = pm.step(xi)
    if math.isfinite(pm.xi_c) and pm.delta2 < 1:
        return "converges", max_steps, xi
    return "diverges", max_steps, xi


def run_point(robot: RobotParams, gait: GaitParams, options) -> dict:
    """Tables ``basin`` (edges), ``basin_grid`` (map iterations) and ``basin_checks`` (simulation)."""
    try:
        g = prepare(robot, gait, options.calibrate_xi, calibrate_speed=options.calibrate_speed)
        require_walkable_cycle(g)
        # just above the lower edge the robot creeps over the crest: give the step time to finish
        sim = simulator_class(options.engine)(
            g.biped, g.path, sample_rate=0.0, friction=g.gait.friction, max_step_time=120.0)
        require_walkable_cycle(g, sim)
    except PointFailure as f:
        return failure_rows("basin", robot, gait, f)
    pm, base = g.map, base_row(g)
    prof = path_profile(g.biped, g.path, pm)
    xi_max, why = upper_edge(g.biped, pm, prof, friction=g.gait.friction)
    basin = {**base, "xi_min": pm.xi_min, "xi_max": xi_max, "xi_c": pm.xi_c, "xi_max_reason": why,
             "case": pm.case, "delta2": pm.delta2, "status": "ok", "reason": ""}
    hi = xi_max if math.isfinite(xi_max) else 10.0 * max(pm.xi_min, 1.0)
    lo = max(pm.xi_min, 1e-3 * hi)
    grid = np.geomspace(lo / 2.0, hi * 1.5, options.grid)
    grid_rows = []
    control = options.control if options.control is not None and options.control.event is not None else None
    controller = step_controller(g, control) if control is not None else None
    if controller is not None:  # issue 21: the basin under feedback (a re-timed path alone is the map's)
        xi_max_closed, why_closed = closed_loop_upper_edge(controller, pm, xi_max, g.gait.friction)
        basin.update(controller="event", xi_min_closed=closed_loop_lower_edge(controller, pm),
                     xi_max_closed=xi_max_closed, xi_max_closed_reason=why_closed)
        sim.step_control = controller  # the checks below: the controlled loop's
    for xi0 in grid:
        if controller is not None:
            fate, steps, final = closed_loop_fate(controller, float(xi0), pm.xi_c, basin["xi_max_closed"],
                                                  options.max_steps)
        else:
            fate, steps, final = iterate_map(pm, float(xi0), xi_max, options.max_steps)
        grid_rows.append({**base, "xi0": float(xi0), "fate": fate, "map_iterations": steps, "xi_final": final,
                          "status": "ok", "reason": ""})
    checks = []
    if options.check:
        margin = options.check_margin
        lower = pm.xi_min if controller is None else basin["xi_min_closed"]
        upper = xi_max if controller is None else basin["xi_max_closed"]  # under feedback: the controlled loop's
        edges = [("lower", lower)] + ([("upper", upper)] if math.isfinite(upper) else [])
        for edge, value in edges:
            if value <= 0:
                continue
            for side, factor in (("inside", 1 + margin if edge == "lower" else 1 - margin),
                                 ("outside", 1 - margin if edge == "lower" else 1 + margin)):
                xi0 = value * factor
                q0, dq0 = cycle_start_state(g.biped, g.path, xi0)
                result = sim.run(q0, dq0, 1, record=False)
                predicted = "completes" if side == "inside" else "fails"
                completed = result.status == "ok"
                checks.append({**base, "xi0": xi0, "edge": edge, "side": side, "predicted": predicted,
                               "sim_status": result.status, "agrees": completed == (side == "inside"),
                               "status": "ok", "reason": result.reason})
    return {"basin": [basin], "basin_grid": grid_rows, "basin_checks": checks}
