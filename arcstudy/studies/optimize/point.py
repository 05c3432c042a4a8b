"""Optimize study (issue 11): the best reference path for one robot under its limits, next to the
paper's path, checked by the full-order simulation.

One point = one (robot, gait). The paper's path (torso calibrated to the target xi_c, as in the
energy study) is measured against the limits and is the first start of the optimiser; the optimum
is then re-measured on fine grids (4001 th3 points, the full impact enumeration) and simulated for
``steps`` steps from its cycle.
"""

from __future__ import annotations

import math

import numpy as np

from ...analysis.cycle import path_profile, upper_edge
from ...analysis.energy import JOINTS as ENERGY_JOINTS
from ...analysis.energy import cost_columns, sampled_works
from ...analysis.limits import CLEARANCE_WINDOW, stance_limits
from ...analysis.optimize import ACTIVE_TOL, ENERGY_OBJECTIVES, VARIABLES, GaitProblem, Limits, optimize_gait
from ...model.params import GaitParams, RobotParams
from ...sim.hybrid import cycle_start_state, simulator_class
from ..common import Gait, PointFailure, prepare
from ..limits import JOINTS
from .front import front_rows
from .mfpt import mfpt_columns, mfpt_objective
from .tables import TABLES, extra_columns, gait_overrides  # noqa: F401  (declarations; re-exported)

SOLVER_SETTINGS = {
    "optimiser": "scipy.optimize.minimize, forward differences (step 1e-7 of each scaled range)",
    "evaluation": "the map's 48 Chebyshev nodes, spectral quadrature; optimum re-measured on 4001 points",
    "design_margins": "friction 1 %, normal force 0.005 M g, clearance 0.2 mm, torque 1 %",
}
#: Simulation vs map agreement required of the check [-] (the simulator's own tolerance is 1e-10).
SIM_MAP_TOL = 1e-6


def limits_from(options) -> Limits:
    mu = math.inf if options.friction is None else float(options.friction)
    xi = (options.xi_c, options.xi_c) if isinstance(options.xi_c, float) else tuple(options.xi_c)
    torque = options.torque_max
    if torque is not None and not isinstance(torque, tuple):
        torque = (float(torque),) * 4
    return Limits(friction=mu, delta2_max=options.delta2_max, min_normal_force=options.min_normal_force,
                  clearance=options.clearance, torque_max=torque,
                  speed=tuple(options.speed) if options.speed is not None else None, xi_c=xi)


def measure(g: Gait, xi_pre: float, mu: float, options=None) -> dict:
    """The metrics of one designed gait on its cycle at pre-impact ``xi_pre`` (fine grids); with the
    study's ``options``, every energy measure (``cost_of_transport``: ``options.energy_measure``'s)."""
    pm, imp = g.map, g.path.impact
    out = {"delta2": pm.delta2, "xi_c": pm.xi_c, "friction_landing": imp.friction_landing,
           "friction_trailing": imp.friction_trailing, "impact_modes": "/".join(imp.modes)}
    if not (math.isfinite(xi_pre) and xi_pre > pm.xi_min):
        return out
    lim = stance_limits(g.biped, g.path, pm, xi_pre, points=4001)
    xi_max, _ = upper_edge(g.biped, pm, path_profile(g.biped, g.path, pm), friction=mu)
    if options is not None:
        works = lim.works(options.actuator_model(), options.regeneration)
        out.update(cost_columns(works, lim.weight, lim.step_length, options.energy_measure))
        out.update({f"work_{sign}_{j}": works[f"work_{sign}_{j}"] for j in ENERGY_JOINTS
                    for sign in ("positive", "negative")})
    else:
        out["cost_of_transport"] = lim.cost_of_transport
    out.update(stance_friction=lim.friction_ratio,
               stance_normal_force=lim.normal_force, clearance=lim.clearance, speed=lim.speed,
               basin_width=(min(xi_max, 100.0 * xi_pre) - pm.xi_min) / xi_pre,
               **{f"max_torque_{j}": float(t) for j, t in zip(JOINTS, lim.max_torques)})
    return out


def violations(m: dict, limits: Limits) -> list:
    """The limits a measured gait violates (the same limits the optimiser imposes, without margins)."""
    bad = []

    def over(key, bound):
        value = m.get(key, math.nan)
        return not (value <= bound)

    if over("delta2", limits.delta2_max + ACTIVE_TOL):  # the solver's feasibility tolerance
        bad.append("delta2")
    if not m.get("cost_of_transport", math.nan) == m.get("cost_of_transport", math.nan):
        bad.append("no_cycle")
        return bad
    if over("friction_landing", limits.friction):
        bad.append("impact_friction")
    if over("stance_friction", limits.friction):
        bad.append("stance_friction")
    if not m["stance_normal_force"] >= limits.min_normal_force:
        bad.append("normal_force")
    if not m["clearance"] >= limits.clearance:
        bad.append("clearance")
    if limits.torque_max is not None and any(
            m[f"max_torque_{j}"] > t for j, t in zip(JOINTS, limits.torque_max)):
        bad.append("torque")
    if limits.speed is not None and not limits.speed[0] <= m["speed"] <= limits.speed[1]:
        bad.append("speed")
    return bad


def simulate_check(g: Gait, xi_c: float, limits: Limits, options) -> dict:
    """Full-order simulation from the cycle: agreement with the map and every limit at every sample."""
    mu = limits.friction
    sim = simulator_class(options.engine)(g.biped, g.path, friction=mu, sample_rate=options.sample_rate)
    q0, dq0 = cycle_start_state(g.biped, g.path, xi_c)
    result = sim.run(q0, dq0, options.steps, record=True)
    weight = g.biped.total_mass * g.biped.robot.gravity
    steps = result.steps
    errors = [abs(s.xi_pre - xi_c) / xi_c for s in steps if math.isfinite(s.xi_pre)]
    traj = result.trajectory
    th3 = traj.get("q_th3", np.empty(0))
    window = (th3 <= CLEARANCE_WINDOW * g.path.th3_i) & (th3 >= CLEARANCE_WINDOW * g.path.th3_f)
    heights = traj["swing_height"][window] if len(th3) else np.empty(0)
    out = {
        "sim_status": result.status,
        "sim_steps": len(steps),
        "sim_map_error": max(errors) if errors else math.nan,
        # the impacts are those of the cycle to SIM_MAP_TOL: their ratio is the designed one
        "sim_max_friction": max([s.max_friction_ratio for s in steps] + [g.path.impact.friction_landing]),
        "sim_min_normal_force": min(s.min_normal_force for s in steps) / weight if steps else math.nan,
        "sim_min_clearance": float(np.min(heights)) if heights.size else math.nan,
    }
    failed = []
    if result.status != "ok" or len(steps) < options.steps:
        failed.append(f"simulation ended '{result.status}' after {len(steps)} steps ({result.reason})")
    if not out["sim_map_error"] <= SIM_MAP_TOL:
        failed.append(f"simulation vs map {out['sim_map_error']:.2g} > {SIM_MAP_TOL:g}")
    if not out["sim_max_friction"] <= mu:
        failed.append(f"friction ratio {out['sim_max_friction']:.4g} > {mu:g}")
    if not out["sim_min_normal_force"] >= limits.min_normal_force:
        failed.append(f"normal force {out['sim_min_normal_force']:.4g} M g < {limits.min_normal_force:g}")
    if not out["sim_min_clearance"] >= limits.clearance:
        failed.append(f"clearance {out['sim_min_clearance']:.4g} m < {limits.clearance:g}")
    out.update(simulated_works(g, xi_c, limits, options))
    out["sim_checked"] = not failed
    out["_failed"] = "; ".join(failed)
    return out


#: Samples per second of the one-step simulation whose works check the analytic ones (the trapezoid
#: rule on it is good to ~1e-5 of the work).
WORK_SAMPLE_RATE = 5000.0


def simulated_works(g: Gait, xi_c: float, limits: Limits, options) -> dict:
    """One full-order step from the cycle, sampled at WORK_SAMPLE_RATE: its per-actuator absolute
    work (``sim_work_actuator_abs`` [J]), to compare with the analytic ``work_actuator_abs``."""
    sim = simulator_class(options.engine)(g.biped, g.path, friction=limits.friction, sample_rate=WORK_SAMPLE_RATE)
    result = sim.run(*cycle_start_state(g.biped, g.path, xi_c), 1, record=True)
    traj = result.trajectory
    if result.status != "ok" or not traj:
        return {"sim_work_actuator_abs": math.nan}
    rates = np.array([traj[f"dq_{n}"] for n in ("l1", "l2", "th1", "th2")])
    torques = np.array([traj[f"torque_{n}"] for n in ENERGY_JOINTS])
    works = sampled_works(traj["t"], rates, torques, None)
    return {"sim_work_actuator_abs": works["work_actuator_abs"]}


def path_rows(g: Gait, label: str, points: int, base: dict) -> list:
    th3 = np.linspace(g.path.th3_i, g.path.th3_f, points)
    h = g.path.h(th3)
    height = g.biped.gen.swing_foot_vec(g.path.q(th3), g.biped.p)[1]
    return [{**base, "path": label, "th3": float(t), "h1": float(h[0, k]), "torso": float(h[1, k]),
             "l1": float(h[2, k]), "l2": float(h[3, k]), "swing_height": float(height[k]),
             "status": "ok", "reason": ""} for k, t in enumerate(th3)]


def run_point(robot: RobotParams, gait: GaitParams, options) -> dict:
    """Tables ``optimize`` (one row: the optimum without an MFPT requirement), ``optimize_path`` (h_d
    of the optimum and the paper's path) and, with ``options.require``, ``optimize_front`` (one row
    per required MFPT)."""
    tables = _run_point(robot, gait, options)
    if options.require is not None:
        row = tables["optimize"][0]
        start = gait
        if row["status"] == "ok":  # from the optimum without the requirement: it meets the limits
            overrides = gait_overrides(row)
            start = gait.replace(**{**overrides, "final_slopes": tuple(overrides["final_slopes"]),
                                    "friction": gait.friction})
        tables["optimize_front"] = front(robot, start, options)
    return tables


def front(robot: RobotParams, start: GaitParams, options) -> list:
    """The ``optimize_front`` rows of one robot (``studies.optimize_front``), from ``start``."""
    limits = limits_from(options)
    base = {"radius": robot.radius, "leg_length": robot.leg_length, "friction": limits.friction}
    objective = options.resolved_objective
    if objective not in ENERGY_OBJECTIVES:
        objective = options.energy_measure  # the front is of a cost against the MFPT
    args = {"free": options.free, "objective": objective, "limits": limits, "degree": options.degree,
            "actuators": options.actuator_model(), "regeneration": options.regeneration}
    return front_rows(robot, start, args, options, measure, violations, base)


def _run_point(robot: RobotParams, gait: GaitParams, options) -> dict:
    limits = limits_from(options)
    mu = limits.friction
    xi_target = 0.5 * (limits.xi_c[0] + limits.xi_c[1])
    base = {"radius": robot.radius, "leg_length": robot.leg_length, "friction": mu}
    objective = options.resolved_objective
    row = {**base, "objective": objective, "free": ",".join(options.free),
           "step_angle": gait.step_angle, "torso_angle": gait.torso_angle}
    rows_path = []

    # the paper's path: its design with the torso calibrated to the target xi_c (the energy study's)
    try:
        paper = prepare(robot, gait, calibrate_xi=xi_target if "torso_angle" in options.free else None)
    except PointFailure as f:
        paper = None
        row.update(paper_feasible=False, paper_violations=f.status)
    if paper is not None:
        pm = measure(paper, paper.map.xi_c, mu, options)
        row.update({f"paper_{k}": v for k, v in pm.items()})
        bad = violations(pm, limits)
        row.update(paper_feasible=not bad, paper_violations=",".join(bad))
        rows_path += path_rows(paper, "paper", options.path_points, base)
    mfpt_reasons = []
    if options.mfpt is not None:
        columns, why = mfpt_columns(paper, options, "paper_")
        row.update(columns, height_std=options.mfpt.height_std)
        mfpt_reasons += [f"paper path MFPT: {why}"] if why else []

    external = mfpt_objective(robot, options) if objective == "mfpt" else None
    problem_args = {"free": options.free, "objective": objective, "limits": limits, "degree": options.degree,
                    "actuators": options.actuator_model(), "regeneration": options.regeneration}
    start = paper.gait if paper is not None else gait
    problem = GaitProblem(robot, start, **problem_args, external_objective=external)
    res = optimize_gait(problem, starts=options.starts, seed=options.seed, perturbation=options.perturbation,
                        method=options.method, max_iterations=options.max_iterations)
    row.update(converged=res.converged, iterations=res.iterations, evaluations=res.evaluations,
               starts=len(res.starts), starts_feasible=sum(s["feasible"] for s in res.starts),
               best_start=res.best_start, active_constraints=",".join(res.active),
               kkt_residual=res.kkt_residual, max_violation=res.max_violation, seconds=res.seconds,
               objective_value=res.objective,
               step_angle=res.gait.step_angle, torso_angle=res.gait.torso_angle)
    for name, attr, index, _, _ in VARIABLES:
        if name not in ("step_angle", "torso_angle"):
            value = getattr(res.gait, attr)
            row[name] = float(value[index] if index is not None else value)
    row.update(degree=res.gait.degree, **extra_columns(res.gait.extra_coefficients))
    if not res.feasible:
        row.update(sim_checked=False, status="infeasible", reason=res.reason)
        return {"optimize": [row], "optimize_path": rows_path}

    opt = prepare(robot, res.gait, require_admissible=False)  # the full impact enumeration at mu
    if not opt.path.impact.admissible or not math.isfinite(opt.map.xi_c):
        why = opt.path.impact.reason or f"the optimum has no cycle ({opt.map.case})"
        row.update(sim_checked=False, status=opt.path.impact.failure or "no_cycle", reason=why)
        return {"optimize": [row], "optimize_path": rows_path}
    m = measure(opt, opt.map.xi_c, mu, options)
    row.update(m)
    rows_path += path_rows(opt, "optimum", options.path_points, base)
    reasons = []
    bad = violations(m, limits)
    if bad:
        reasons.append("the optimum, re-measured on 4001 points, violates " + ",".join(bad))
    if options.simulate:
        check = simulate_check(opt, opt.map.xi_c, limits, options)
        failed = check.pop("_failed")
        row.update(check)
        if failed:
            reasons.append("full-order check: " + failed)
    else:
        row["sim_checked"] = False
    if options.mfpt is not None:
        columns, why = mfpt_columns(opt, options)
        row.update(columns)
        mfpt_reasons += [f"MFPT: {why}"] if why else []
    reasons += mfpt_reasons
    row.update(status="ok", reason="; ".join(reasons))
    return {"optimize": [row], "optimize_path": rows_path}
