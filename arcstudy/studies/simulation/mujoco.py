"""The simulation study on MuJoCo's plant (``simulation: {engine: mujoco}``): the simulation table's
columns, step by step against the analytic map, from ``sim.mujoco_sim``."""

from __future__ import annotations

import math


from ...analysis.speed import step_length
from ...sim.hybrid import cycle_start_state, simulator_class
from ...sim.mujoco_sim import MujocoSimulator, terrain_boxes
from ..common import PointFailure, base_row, failure_rows, gains_from, prepare, start_xi, step_lengths

#: The simulation table's ``impact_case`` of a step on the soft-contact plant.
SOFT_IMPACT = "soft"


def mujoco_simulator(g, options) -> MujocoSimulator:
    """The MuJoCo simulator of a prepared gait with a simulation section's settings."""
    mj = options.mujoco
    return MujocoSimulator(g.biped, g.path, gains=gains_from(options), contact=mj.contact(g.gait.friction),
                           control_rate=mj.control_rate, slip_tolerance=mj.slip_tolerance,
                           max_step_time=options.max_step_time, sample_rate=options.sample_rate)


def ground_boxes(g, options, q0, dq0):
    """The boxes of ``options.ground`` (None on flat ground), placed from the rigid run's footholds."""
    if not any(options.ground):
        return None
    rigid = simulator_class("fast")(g.biped, g.path, friction=g.gait.friction, rtol=1e-8, atol=1e-8,
                                    sample_rate=0.0, max_step_time=options.max_step_time)
    result = rigid.run(q0, dq0, len(options.ground) + 1, record=False, ground=options.ground)
    return terrain_boxes(result.steps, g.robot.radius, g.path.th3_i, g.path.th3_f, step_length(g.biped, g.path))


def run_point(robot, gait, options) -> dict:
    """Tables ``simulation`` and ``trajectory`` of the run on MuJoCo's plant."""
    try:
        g = prepare(robot, gait, options.calibrate_xi, calibrate_speed=options.calibrate_speed)
        xi0 = start_xi(g, options)
    except PointFailure as f:
        return failure_rows("simulation", robot, gait, f)
    pm, base = g.map, base_row(g)
    q0, dq0 = cycle_start_state(g.biped, g.path, xi0, h_error=options.h_error, dh_error=options.dh_error)
    sim = mujoco_simulator(g, options)
    result = sim.run(q0, dq0, options.steps, ground=options.ground, boxes=ground_boxes(g, options, q0, dq0))
    steps = result.steps
    xi_map, previous = [], xi0
    for rec in steps:
        xi_map.append(float(pm.step(previous)) if math.isfinite(previous) else math.nan)
        previous = rec.xi_pre
    columns = {**base, "engine": "mujoco",
               "step": [r.step for r in steps], "t_start": [r.t_start for r in steps],
               "duration": [r.duration for r in steps], "xi_start": [r.xi_start for r in steps],
               "th3_pre": [r.th3_pre for r in steps], "dth3_pre": [r.dth3_pre for r in steps],
               "tracking_error": [r.tracking_error for r in steps],
               "min_normal_force": [r.min_normal_force for r in steps],
               "max_friction_ratio": [r.max_friction_ratio for r in steps],
               "impact_case": [SOFT_IMPACT if r.status == "ok" else "" for r in steps],
               "x_origin": [r.x_origin for r in steps], "ground_height": [r.ground_height for r in steps],
               "y_origin": [r.y_origin for r in steps], "step_length": step_lengths(g, steps),
               "xi_sim": [r.xi_pre for r in steps], "xi_map": xi_map, "xi_c": pm.xi_c, "delta2": pm.delta2,
               "step_status": [r.status for r in steps], "status": result.status,
               "reason": [r.reason or result.reason for r in steps]}
    tables = {"simulation": columns}
    traj = result.trajectory
    if traj:
        tables["trajectory"] = {**base, **{k: v for k, v in traj.items()}, "step": traj["step"].astype(int),
                                "status": "ok"}
    return tables
