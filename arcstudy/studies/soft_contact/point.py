"""The same gait on a soft-contact engine (issue 24): MuJoCo's plant against the rigid model.

For each MuJoCo setting (``soft_contact.settings``) the point's gait runs twice on MuJoCo's plant
(``sim.mujoco_sim``) and twice on the tool's rigid simulation: from the map's cycle (nominal) and
from ``(1 + perturbation) xi_c`` (perturbed). From those runs: the mean pre-impact xi, step period
and speed against the map's cycle; MuJoCo's own cycle (the fixed point of an affine fit
``xi_k+1 = a xi_k + b`` over both runs' steps); and delta2, the decay per step of the difference
between the perturbed and the nominal run (a least-squares fit of its logarithm), against the
map's slope.
"""

from __future__ import annotations

import math

import numpy as np

from ...analysis.speed import cycle_speed, step_duration
from ...sim.hybrid import cycle_start_state, simulator_class
from ...sim.mujoco_sim import MujocoSimulator
from ..common import PointFailure, base_row, failure_rows, prepare
from ..common import gains_from

SOLVER_SETTINGS = {"rigid": "the tool's simulation (DOP853, rtol = atol = 1e-10)",
                   "mujoco": "MuJoCo's plant of the exported MJCF (arcstudy.export), the tool's controller at "
                             "soft_contact.settings[i].control_rate"}


def _xis(result) -> list:
    """Pre-impact xi of each step of a run ([] for no run)."""
    return [] if result is None else [s.xi_pre for s in result.steps]


def _decay(nominal, perturbed) -> float:
    """exp of the least-squares slope of log |perturbed_k - nominal_k| over k (NaN if < 2 usable)."""
    n = min(len(nominal), len(perturbed))
    d = np.abs(np.asarray(perturbed[:n], float) - np.asarray(nominal[:n], float))
    k = np.arange(n)
    keep = np.isfinite(d) & (d > 0)
    if keep.sum() < 2:
        return math.nan
    return float(np.exp(np.polyfit(k[keep], np.log(d[keep]), 1)[0]))


#: Smallest 1 - a for which the fitted cycle b / (1 - a) is reported: nearer a = 1 the fixed point
#: is an extrapolation many times the runs' length, and the fit's error is amplified by 1 / (1 - a).
FIT_MIN_CONTRACTION = 0.03


def _fixed_point(runs) -> float:
    """b / (1 - a) of the affine fit xi_k+1 = a xi_k + b over consecutive steps of the runs (NaN when
    1 - a < ``FIT_MIN_CONTRACTION``)."""
    x, y = [], []
    for xs in runs:
        xs = [v for v in xs if math.isfinite(v)]
        x += xs[:-1]
        y += xs[1:]
    if len(x) < 2 or np.ptp(x) == 0:
        return math.nan
    a, b = np.polyfit(x, y, 1)
    return float(b / (1 - a)) if 1 - a >= FIT_MIN_CONTRACTION else math.nan


def _speed(origins, starts) -> float:
    if len(origins) < 2 or starts[-1] <= starts[0]:
        return math.nan
    return float((origins[-1] - origins[0]) / (starts[-1] - starts[0]))


def _mean(values) -> float:
    values = [v for v in values if math.isfinite(v)]
    return float(np.mean(values)) if values else math.nan


def run_point(robot, gait, options) -> dict:
    """Tables ``soft_contact`` (one row per MuJoCo setting) and ``soft_contact_steps``."""
    try:
        g = prepare(robot, gait, options.calibrate_xi, calibrate_speed=options.calibrate_speed)
        if not (math.isfinite(g.map.xi_c) and g.map.xi_c > 0):
            raise PointFailure("no_cycle", "the map has no cycle to start from")
    except PointFailure as f:
        return failure_rows("soft_contact", robot, gait, f)
    pm, base = g.map, base_row(g)
    gains = gains_from(options)
    starts = {"nominal": cycle_start_state(g.biped, g.path, pm.xi_c)}
    if options.perturb:
        starts["perturbed"] = cycle_start_state(g.biped, g.path, pm.xi_c, xi_scale=1.0 + options.perturbation)
    rigid_sim = simulator_class(options.engine)(g.biped, g.path, gains=gains, friction=g.gait.friction,
                                                sample_rate=0.0, max_step_time=options.max_step_time)
    rigid = {run: rigid_sim.run(*state, options.steps, record=False) for run, state in starts.items()}
    rows, step_rows = [], []
    for run, result in rigid.items():
        for rec in result.steps:
            step_rows.append({**base, "setting": -1, "engine": "rigid", "start": run, "step": rec.step,
                              "xi_pre": rec.xi_pre, "duration": rec.duration, "x_origin": rec.x_origin,
                              "double_support": 0.0, "slip": 0.0, "step_status": rec.status, "status": "ok"})
    r_nom = rigid["nominal"].steps
    r_ok = [s for s in r_nom if s.status == "ok"]
    common = {"xi_c": pm.xi_c, "period_map": step_duration(pm, pm.xi_c), "speed_map": cycle_speed(g.biped, g.path, pm),
              "delta2_map": pm.delta2, "xi_rigid": _mean([s.xi_pre for s in r_ok]),
              "period_rigid": _mean([s.duration for s in r_ok]),
              "speed_rigid": _speed([s.x_origin for s in r_nom], [s.t_start for s in r_nom]),
              "delta2_rigid": _decay([s.xi_pre for s in r_nom], _xis(rigid.get("perturbed"))),
              "rigid_status": rigid["nominal"].status}
    for index, setting in enumerate(options.settings):
        sim = MujocoSimulator(g.biped, g.path, gains=gains, contact=setting.contact(g.gait.friction),
                              control_rate=setting.control_rate, slip_tolerance=setting.slip_tolerance,
                              max_step_time=options.max_step_time)
        soft = {run: sim.run(*state, options.steps) for run, state in starts.items()}
        for run, result in soft.items():
            for rec in result.steps:
                step_rows.append({**base, "setting": index, "engine": "mujoco", "start": run, "step": rec.step,
                                  "xi_pre": rec.xi_pre, "duration": rec.duration, "x_origin": rec.x_origin,
                                  "double_support": rec.double_support, "slip": rec.slip, "step_status": rec.status,
                                  "status": "ok"})
        nom = soft["nominal"]
        ok = [s for s in nom.steps if s.status == "ok"]
        xi_nom = [s.xi_pre for s in nom.steps]
        xi_mujoco, period_mujoco = _mean([s.xi_pre for s in ok]), _mean([s.duration for s in ok])
        status, reason = nom.status, nom.reason
        if status == "ok" and "perturbed" in soft and not soft["perturbed"].success:
            status, reason = soft["perturbed"].status, f"perturbed run: {soft['perturbed'].reason}"
        rows.append({**base, "setting": index, "timestep": setting.timestep, "solref_time": setting.solref[0],
                     "solref_damping": setting.solref[1], "solimp_d0": setting.solimp[0],
                     "friction": sim.contact.friction, "steps_per_run": options.steps, "mujoco_steps": len(ok),
                     **common, "xi_mujoco": xi_mujoco,
                     "xi_cycle_mujoco": _fixed_point([xi_nom, _xis(soft.get("perturbed"))]),
                     "xi_diff": xi_mujoco / common["xi_rigid"] - 1.0,
                     "period_mujoco": period_mujoco, "period_diff": period_mujoco / common["period_rigid"] - 1.0,
                     "speed_mujoco": _speed([s.x_origin for s in nom.steps], [s.t_start for s in nom.steps]),
                     "delta2_mujoco": _decay(xi_nom, _xis(soft.get("perturbed"))),
                     "double_support": _mean([s.double_support for s in ok]),
                     "slip": max([s.slip for s in nom.steps], default=math.nan),
                     "penetration": max([s.penetration for s in nom.steps], default=math.nan),
                     "max_friction_ratio": max([s.max_friction_ratio for s in ok], default=math.nan),
                     "status": status, "reason": reason})
    return {"soft_contact": rows, "soft_contact_steps": step_rows}
