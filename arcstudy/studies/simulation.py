"""Simulation study (paper Figs 3, 4, 11): the full-order closed loop over many steps, step by step
against the analytic map."""

from __future__ import annotations

import math

import numpy as np

from ..control.tracking import Gains
from ..model.params import GaitParams, RobotParams
from ..sim.hybrid import DEFAULT_ATOL, DEFAULT_RTOL, cycle_start_state, simulator_class
from .common import PointFailure, base_row, failure_rows, prepare

SOLVER_SETTINGS = {"integrator": "DOP853: numba-compiled with scipy's tableau and step control (engine "
                                 "'fast', default) or scipy solve_ivp (engine 'reference')",
                   "events": "terminal, direction-aware; refined to |g| <= 1e-12 of its scale",
                   "default_rtol": DEFAULT_RTOL, "default_atol": DEFAULT_ATOL}


def gains_from(options) -> Gains:
    if options.kp is not None or options.kd is not None:
        omega = options.omega
        kp = tuple(options.kp) if options.kp is not None else (omega ** 2,) * 4
        kd = tuple(options.kd) if options.kd is not None else (2 * omega,) * 4
        return Gains(kp=kp, kd=kd)
    return Gains.critically_damped(options.omega)


def start_xi(g, options) -> float:
    """Pre-impact xi of the step before the first: the cycle's xi_c (or ``xi_pre``), times ``xi_scale``."""
    xi = options.xi_pre if options.xi_pre is not None else g.map.xi_c
    if xi is None or not math.isfinite(xi):
        raise PointFailure("no_start", "no cycle to start from: set simulation.xi_pre")
    return options.xi_scale * xi


def run_point(robot: RobotParams, gait: GaitParams, options) -> dict:
    """Tables ``simulation`` (one row per step) and ``trajectory`` (time series)."""
    try:
        g = prepare(robot, gait, options.calibrate_xi, calibrate_speed=options.calibrate_speed)
        xi0 = start_xi(g, options)
    except PointFailure as f:
        return failure_rows("simulation", robot, gait, f)
    pm, base = g.map, base_row(g)
    sim = simulator_class(options.engine)(g.biped, g.path, gains=gains_from(options), friction=g.gait.friction,
                    rtol=options.rtol, atol=options.atol, sample_rate=options.sample_rate,
                    max_step_time=options.max_step_time)
    q0, dq0 = cycle_start_state(g.biped, g.path, xi0, h_error=options.h_error, dh_error=options.dh_error)
    result = sim.run(q0, dq0, options.steps, record=options.sample_rate > 0, ground=options.ground)
    rows, previous = [], None
    for rec in result.steps:
        xi_map = float(pm.step(previous)) if previous is not None else float(pm.zd.xi(g.path.th3_f, rec.xi_start))
        rows.append({**base, "engine": options.engine, "step": rec.step, "t_start": rec.t_start, "duration": rec.duration,
                     "xi_start": rec.xi_start, "xi_sim": rec.xi_pre, "xi_map": xi_map, "xi_c": pm.xi_c,
                     "delta2": pm.delta2, "th3_pre": rec.th3_pre, "dth3_pre": rec.dth3_pre,
                     "tracking_error": rec.tracking_error, "min_normal_force": rec.min_normal_force,
                     "max_friction_ratio": rec.max_friction_ratio, "impact_case": rec.impact_case,
                     "x_origin": rec.x_origin, "ground_height": rec.ground_height, "y_origin": rec.y_origin,
                     "step_status": rec.status, "status": result.status,
                     "reason": rec.reason or result.reason})
        previous = rec.xi_pre
    traj = result.trajectory
    tables = {"simulation": rows}
    if traj:
        n = len(traj["t"])
        origins = {rec.step: rec.x_origin for rec in result.steps}
        step_idx = traj["step"].astype(int)
        x_origin = np.array([origins.get(k, np.nan) for k in step_idx])
        cols = {k: v for k, v in traj.items()}
        cols["x_origin"] = x_origin
        # each sample is a valid state of the run: the run's outcome is the simulation table's status
        tables["trajectory"] = [{**base, **{k: (int(v[i]) if k == "step" else float(v[i])) for k, v in cols.items()},
                                 "status": "ok"} for i in range(n)]
    return tables
