"""Floquet study: eigenvalues of the full-order step map at the cycle, against delta2."""

from __future__ import annotations

import math

import numpy as np

from ...analysis.floquet import FloquetError, floquet_multipliers
from ...model.params import GaitParams, RobotParams
from ...sim.hybrid import cycle_start_state, simulator_class
from ..common import PointFailure, base_row, failure_rows, prepare
from ..common import gains_from


def run_point(robot: RobotParams, gait: GaitParams, options) -> dict:
    """Table ``floquet``: one row per multiplier (index by decreasing modulus)."""
    try:
        g = prepare(robot, gait, options.calibrate_xi, calibrate_speed=options.calibrate_speed)
        if not math.isfinite(g.map.xi_c):
            raise PointFailure("no_cycle", "the analytic map has no cycle to linearise about")
        sim = simulator_class(options.engine)(g.biped, g.path, gains=gains_from(options), friction=g.gait.friction,
                        rtol=options.rtol, atol=options.rtol, sample_rate=0.0, ground_tolerance=1e-4)
        x_star = np.concatenate(cycle_start_state(g.biped, g.path, g.map.xi_c))
        fr = floquet_multipliers(sim, x_star, g.map.delta2, eps=options.eps)
    except PointFailure as f:
        return failure_rows("floquet", robot, gait, f)
    except FloquetError as exc:
        return failure_rows("floquet", robot, gait, PointFailure("step_failed", str(exc)))
    base = base_row(g)
    rows = [{**base, "index": k, "modulus": float(abs(lam)), "real": float(lam.real), "imag": float(lam.imag),
             "is_zero_dynamics": k == fr.zero_dynamics_index, "delta2": g.map.delta2, "xi_c": g.map.xi_c,
             "fixed_point_residual": fr.fixed_point_residual, "eps": fr.eps, "engine": options.engine, "status": "ok", "reason": ""}
            for k, lam in enumerate(fr.multipliers)]
    return {"floquet": rows}
