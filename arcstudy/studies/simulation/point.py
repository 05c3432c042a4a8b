"""Simulation study (paper Figs 3, 4, 11): the full-order closed loop over many steps, step by step
against the analytic map."""

from __future__ import annotations


import math

import numpy as np

from ...analysis.energy import cost_columns, sampled_works
from ...model.params import GaitParams, RobotParams
from ...sim.hybrid import DEFAULT_ATOL, DEFAULT_RTOL, cycle_start_state, simulator_class
from ..common import (PointFailure, base_row, failure_rows, gains_from, prepare, require_walkable_cycle, start_xi,
                     step_lengths)
from ..control import controller_name, log_columns, step_controller

SOLVER_SETTINGS = {"integrator": "DOP853: numba-compiled with scipy's tableau and step control (engine "
                                 "'fast', default)",
                   "events": "terminal, direction-aware; refined to |g| <= 1e-12 of its scale",
                   "default_rtol": DEFAULT_RTOL, "default_atol": DEFAULT_ATOL}


#: The energy measures' columns of a step (NaN without trajectory samples).
_ENERGY_COLUMNS = ("work_total_power", "work_actuator_abs", "work_positive", "work_negative", "work_electrical",
                   "cot_total_power", "cot_actuator_abs", "cot_positive_work", "cot_electrical",
                   "cost_of_transport")


def step_energies(g, steps, traj: dict, options) -> dict:
    """Per step: its length and every energy measure (``analysis.energy``), integrated by the trapezoid
    rule over the step's trajectory samples (``sample_rate``: at 100 Hz the works are good to about
    1e-2, at 5 kHz to about 1e-5; NaN when no trajectory is recorded).

    A step's length is the next step's origin minus its own; the last step's is the path's (its
    length on level ground)."""
    lengths = step_lengths(g, steps)
    out = {name: [math.nan] * len(steps) for name in _ENERGY_COLUMNS}
    out["step_length"] = lengths
    out["energy_measure"] = [options.measure] * len(steps)
    if not traj or not steps:
        return out
    actuators, weight = options.actuator_model(), g.biped.total_mass * g.biped.robot.gravity
    index = traj["step"].astype(int)
    rates = np.array([traj[f"dq_{n}"] for n in ("l1", "l2", "th1", "th2")])
    torques = np.array([traj[f"torque_{n}"] for n in ("knee1", "knee2", "hip1", "hip2")])
    for k, rec in enumerate(steps):
        rows = np.flatnonzero(index == rec.step)
        if rows.size < 2 or rec.status != "ok":
            continue
        works = sampled_works(traj["t"][rows], rates[:, rows], torques[:, rows], actuators, options.regeneration)
        for name, value in cost_columns(works, weight, lengths[k], options.measure).items():
            if name in out:
                out[name][k] = value
    return out


def run_point(robot: RobotParams, gait: GaitParams, options) -> dict:
    """Tables ``simulation`` (one row per step) and ``trajectory`` (time series)."""
    if options.engine == "mujoco":  # the same controller on MuJoCo's plant (issue 24)
        from .mujoco import run_point as run_on_mujoco
        return run_on_mujoco(robot, gait, options)
    try:
        g = prepare(robot, gait, options.calibrate_xi, calibrate_speed=options.calibrate_speed)
        xi0 = start_xi(g, options)
        if options.xi_pre is None:  # a run from (near) the cycle: the cycle must walk
            require_walkable_cycle(g)
        sim = simulator_class(options.engine)(g.biped, g.path, gains=gains_from(options), friction=g.gait.friction,
                                              rtol=options.rtol, atol=options.atol, sample_rate=options.sample_rate,
                                              max_step_time=options.max_step_time, ground_tolerance=options.scuff_tolerance,
                                              step_control=step_controller(g, options.control))
        if options.xi_pre is None:
            require_walkable_cycle(g, sim)
    except PointFailure as f:
        return failure_rows("simulation", robot, gait, f)
    pm, base = g.map, base_row(g)
    q0, dq0 = cycle_start_state(g.biped, g.path, xi0, h_error=options.h_error, dh_error=options.dh_error)
    result = sim.run(q0, dq0, options.steps, record=options.sample_rate > 0, ground=options.ground)
    steps, previous, xi_map = result.steps, None, []
    for rec in steps:
        xi_map.append(float(pm.step(previous)) if previous is not None else float(pm.zd.xi(g.path.th3_f, rec.xi_start)))
        previous = rec.xi_pre
    # columns, not a dict per step: the runner checks and writes them column-wise
    per_step = ("step", "t_start", "duration", "xi_start", "th3_pre", "dth3_pre", "tracking_error",
                "min_normal_force", "max_friction_ratio", "scuff_depth", "scuff_duration", "impact_case",
                "x_origin", "ground_height", "y_origin")
    columns = {**base, "engine": options.engine, **{name: [getattr(rec, name) for rec in steps] for name in per_step},
               "xi_sim": [rec.xi_pre for rec in steps], "xi_map": xi_map, "xi_c": pm.xi_c, "delta2": pm.delta2,
               "step_status": [rec.status for rec in steps], "status": result.status,
               "reason": [rec.reason or result.reason for rec in steps]}
    if options.control is not None and options.control.active:
        columns.update(controller=controller_name(options.control), **log_columns(result.control, len(steps)))
    traj = result.trajectory
    columns.update(step_energies(g, steps, traj, options))
    tables = {"simulation": columns}
    if traj:
        origins = {rec.step: rec.x_origin for rec in steps}
        step_idx = traj["step"].astype(int)
        # each sample is a valid state of the run: the run's outcome is the simulation table's status
        tables["trajectory"] = {**base, **traj, "step": step_idx,
                                "x_origin": np.array([origins.get(k, np.nan) for k in step_idx]), "status": "ok"}
    return tables
