"""Robustness as a requirement (issue 20): per radius, the cheapest gait with a mean first passage
time of at least N steps on a roughness, for each N of ``optimize.require.mfpt`` (the front of cost
against MFPT), each front point checked by Monte Carlo; and, over the radii of a sweep, the
decision: per required N, the cheapest radius whose gait meets it.

The requirement is imposed with the smooth surrogate chain (``analysis.mfpt_surrogate``) inside the
optimiser (``Limits.mfpt``). The N are solved in increasing order, each from the previous
optimum (a continuation), then once more backwards wherever the solver stopped short: the cost
rises with N (``front_rows``).
"""

from __future__ import annotations

import math
from dataclasses import replace

import pandas as pd

from ...analysis.first_passage import geometric_mfpt
from ...analysis.mfpt_surrogate import surrogate_mfpt
from ...analysis.optimize import ACTIVE_TOL, MFPT_SCALE, RESTORE_BUDGET, GaitProblem, optimize_from
from ...model.params import GaitParams, RobotParams
from ...sim.hybrid import cycle_start_state
from ..common import Gait, PointFailure, prepare

#: The Monte Carlo interval is widened by this fraction each way before the chain's MFPT is
#: compared with it (the issue's acceptance: the chain is a model of the walk, not the walk).
MC_WIDEN = 0.25
#: A front point's surrogate MFPT meets N when it is at least MET * N: the optimiser's feasibility
#: tolerance on its constraint log10(MFPT / N) / MFPT_SCALE (0.23 %). The decision had 0.1 %, so an
#: optimum the optimiser counted as meeting N = 10 (9.988) was left out of it (D491).
MET = 10.0 ** (-ACTIVE_TOL * MFPT_SCALE)
#: A point whose restoration from the optimum before stalls is tried from up to this many optima
#: of smaller N, the nearest N first (D491).
RETRIES = 2
#: A front point costs more than the one before it by at least -this (relative): the optimiser's
#: tolerance on the cost.
FRONT_TOL = 1e-3


def monte_carlo(g: Gait, std: float, runs: int, max_steps: int, seed: int, terrain) -> dict:
    """Monte Carlo MFPT of a designed gait's cycle on normal landing heights (the terrain study's
    walks: its simulator, streams and censoring-aware estimate; ``terrain`` the terrain study's
    options that set the simulator). NaNs when the cycle does not walk."""
    from ..step_height.point import make_simulator
    from ..terrain.point import draw_heights, point_key, run_stream, walk

    out = {"mfpt_mc": math.nan, "mfpt_mc_low": math.nan, "mfpt_mc_high": math.nan, "mc_falls": 0, "mc_steps": 0,
           "mc_failures": ""}
    if not math.isfinite(g.map.xi_c):
        return out
    sim = make_simulator(g, terrain)
    q0, dq0 = cycle_start_state(g.biped, g.path, g.map.xi_c)
    key = point_key(g.robot, g.gait)
    steps, failures = [], []
    for r in range(runs):
        heights = draw_heights(run_stream(seed, key, 0, r), std, "normal", max_steps)
        completed, failure = walk(sim, q0, dq0, heights)
        steps.append(completed)
        failures.append(failure)
    fell = sum(f != "ok" for f in failures)
    estimate = geometric_mfpt(int(fell), int(sum(steps)))
    counts = pd.Series([f for f in failures if f != "ok"], dtype=object).value_counts()
    out.update(mfpt_mc=estimate.mfpt, mfpt_mc_low=estimate.low, mfpt_mc_high=estimate.high, mc_falls=int(fell),
               mc_steps=int(sum(steps)), mc_failures=",".join(f"{k}:{v}" for k, v in counts.items()))
    return out


def agreement(row: dict) -> str:
    """"" when the Monte Carlo interval, widened by MC_WIDEN, holds the chain's MFPT; else why not."""
    chain, low, high = row["mfpt_markov"], row["mfpt_mc_low"], row["mfpt_mc_high"]
    if not (math.isfinite(low) and not math.isnan(chain)):
        return "no Monte Carlo to compare"
    if (1.0 - MC_WIDEN) * low <= chain <= (1.0 + MC_WIDEN) * high:
        return ""
    side = "above" if chain > high else "below"
    return (f"the surrogate chain's MFPT {chain:.3g} is {side} the Monte Carlo interval [{low:.3g}, {high:.3g}] "
            f"widened by {MC_WIDEN:.0%} (falls seen: {row.get('mc_failures') or 'none'}; the surrogate models "
            "trips, rocking back, impacts and the stance foot's lift-off and slip, on the path and in the "
            "tracking transient after an impact, not the transient's effect on the next step's xi)")


def front_rows(robot: RobotParams, start: GaitParams, problem_args: dict, options, measure, violations,
               base: dict) -> list:
    """One ``optimize_front`` row per required MFPT (increasing).

    ``problem_args`` are ``GaitProblem``'s (free, objective, limits, degree, actuators, regeneration);
    ``measure`` and ``violations`` are the optimize study's.

    Two passes make the front monotone: forward, in increasing N, the first from ``start`` (the
    optimum without the requirement), each later one from the optimum before it; then backward, a
    point whose cost is above the next's (the solver stopped short) or that found no feasible design
    where a larger N did, is solved again from the next point's optimum. That design meets the
    smaller N too (its MFPT is above the larger one), and the solver keeps a feasible start unless
    it finds a cheaper design: the cost can then only rise with N. Each point is measured once, at
    the end; a cost that still falls as N rises (re-measured on the fine grid, beyond FRONT_TOL) is
    the row's status, ``not_monotone``.
    """
    req = options.require
    limits0 = problem_args["limits"]
    required = list(req.required())
    mfpt_cache: dict = {}  # every point's designs' surrogate MFPT, whatever N is required of them

    def solve(n, z0):
        limits = replace(limits0, mfpt=n, height_std=req.height_std)
        problem = GaitProblem(robot, start, **{**problem_args, "limits": limits}, mfpt_cache=mfpt_cache)
        if z0 is not None:
            problem.z0 = z0
        res = optimize_from(problem, max_iterations=req.max_iterations)
        z = problem.scale(list(res.values.values())) if res.feasible else None
        return {"res": res, "z": z, "limits": limits, "from": "", "seconds": res.seconds,
                "iterations": res.iterations}

    points, optima = [], []  # optima: (N, design) of every point met so far, in increasing N
    for n in required:
        point = solve(n, optima[-1][1] if optima else None)
        for n_alt, z_alt in optima[-2::-1][:RETRIES]:
            if point["z"] is not None:
                break
            # the restoration from the optimum before stalled: the optimum of a smaller N is
            # another start, further from N but perhaps nearer a design that meets it (D491)
            again = solve(n, z_alt)
            spent = {"seconds": point["seconds"] + again["seconds"],
                     "iterations": point["iterations"] + again["iterations"]}
            # a failed retry keeps the first try's result (from the nearest optimum), with both costs
            point = ({**again, **spent, "from": f"restored from the optimum of N = {n_alt:g}"}
                     if again["z"] is not None else {**point, **spent})
        points.append(point)
        if point["z"] is not None:
            optima.append((n, point["z"]))
    for i in range(len(points) - 2, -1, -1):
        here, after = points[i], points[i + 1]
        if after["z"] is None:
            continue
        if here["z"] is None or here["res"].objective > after["res"].objective * (1.0 + FRONT_TOL):
            again = solve(required[i], after["z"])
            again["seconds"] += here["seconds"]
            again["iterations"] += here["iterations"]
            again["from"] = f"solved again from the optimum of N = {required[i + 1]:g}"
            points[i] = again

    rows, previous_cost = [], -math.inf
    for n, point in zip(required, points):
        res, limits = point["res"], point["limits"]
        row = {**base, "required_mfpt": n, "height_std": req.height_std, "converged": res.converged,
               "iterations": point["iterations"], "max_violation": res.max_violation,
               "active_constraints": ",".join(res.active), "seconds": point["seconds"]}
        cap = RESTORE_BUDGET * req.max_iterations  # a point is infeasible only when its restoration fails
        if not res.feasible and res.iterations >= cap:
            # the solver ran out of iterations short of the requirement: not the front's answer (D471)
            row.update(status="not_converged", mfpt_markov=math.nan,
                       reason=f"the solver stopped at its {cap}-iteration cap before meeting "
                              f"the limits ({res.reason or 'infeasible'})")
            rows.append(row)
            continue
        if not res.feasible:
            row.update(status="infeasible", reason=res.reason, mfpt_markov=math.nan)
            rows.append(row)
            continue
        try:
            opt = prepare(robot, res.gait, require_admissible=False)
        except PointFailure as f:
            row.update(status=f.status, reason=f.reason)
            rows.append(row)
            continue
        m = measure(opt, opt.map.xi_c, limits.friction, options)
        row.update({k: v for k, v in m.items() if k in FRONT_METRICS})
        row["mfpt_markov"] = surrogate_mfpt(opt.biped, opt.path, opt.map.xi_c, req.height_std,
                                            friction=limits.friction).mfpt
        row.update(monte_carlo(opt, req.height_std, req.runs, req.max_steps, req.seed, req.terrain(options.engine)))
        reasons = [point["from"]] if point["from"] else []
        bad = violations(m, limits)
        if bad:
            reasons.append("re-measured on 4001 points, violates " + ",".join(bad))
        why = agreement(row)
        if why:
            reasons.append(why)
        cost = row.get("cost_of_transport", math.nan)
        status = "ok"
        if cost < previous_cost * (1.0 - FRONT_TOL):
            status = "not_monotone"
            reasons.append(f"cheaper than the front point of a smaller N ({cost:.4g} < {previous_cost:.4g}, beyond "
                           f"the tolerance {FRONT_TOL:g})")
        previous_cost = max(previous_cost, cost)
        row.update(status=status, reason="; ".join(reasons))
        rows.append(row)
    return rows


#: The optimize row's metrics a front row carries (every energy measure, delta2, basin, every limit).
FRONT_METRICS = (
    "cost_of_transport", "energy_measure", "work_total_power", "work_actuator_abs", "work_positive",
    "work_negative", "work_electrical", "cot_total_power", "cot_actuator_abs", "cot_positive_work",
    "cot_electrical", "delta2", "xi_c", "basin_width", "friction_landing", "friction_trailing", "impact_modes",
    "stance_friction", "stance_normal_force", "clearance", "max_torque_knee1", "max_torque_knee2",
    "max_torque_hip1", "max_torque_hip2", "speed")


def decision(front: pd.DataFrame) -> pd.DataFrame:
    """Per (required MFPT, roughness): the cheapest radius whose front point is ok and meets the
    requirement by Monte Carlo's upper bound as well as by the chain, with its cost; the runner-up
    and how much dearer it is; every radius's cost in ``costs``.

    A front point counts as meeting N when the chain's MFPT is >= N to the optimiser's own
    tolerance (MET) and Monte Carlo does not contradict it (its interval's upper end, widened by MC_WIDEN, is >= N).
    """
    rows = []
    if front.empty:
        return pd.DataFrame(rows)
    for (required, std), group in front.groupby(["required_mfpt", "height_std"], sort=True):
        ok = group[(group["status"] == "ok")
                   & (group["mfpt_markov"] >= required * MET)
                   & ~(group["mfpt_mc_high"] * (1.0 + MC_WIDEN) < required)].sort_values("cost_of_transport")
        costs = "; ".join(f"R={r:g}: {c:.4g}" if s == "ok" else f"R={r:g}: {s}"
                          for r, c, s in zip(group["radius"], group["cost_of_transport"], group["status"]))
        row = {"required_mfpt": float(required), "height_std": float(std),
               "energy_measure": str(group["energy_measure"].dropna().iloc[0]) if group["energy_measure"].notna().any() else "",
               "radius": math.nan, "cost_of_transport": math.nan, "mfpt_markov": math.nan, "mfpt_mc": math.nan,
               "runner_up_radius": math.nan, "runner_up_cost": math.nan, "feasible_radii": len(ok),
               "costs": costs}
        if len(ok):
            best = ok.iloc[0]
            row.update(radius=float(best["radius"]), cost_of_transport=float(best["cost_of_transport"]),
                       mfpt_markov=float(best["mfpt_markov"]), mfpt_mc=float(best["mfpt_mc"]))
            if len(ok) > 1:
                row.update(runner_up_radius=float(ok.iloc[1]["radius"]),
                           runner_up_cost=float(ok.iloc[1]["cost_of_transport"]))
        rows.append(row)
    return pd.DataFrame(rows)


def summarize(paths, options) -> dict:
    """The optimize study's tables over the whole sweep, from its written tables (``paths``: table
    name -> parquet file): ``decision`` from ``optimize_front`` (with ``optimize.require``) and
    ``radius_scores``, the weighted score, from ``optimize``."""
    out = {}
    if options is not None and "optimize" in paths:
        out["radius_scores"] = radius_scores(pd.read_parquet(paths["optimize"]), options)
    if options is not None and options.require is not None and "optimize_front" in paths:
        out["decision"] = decision(pd.read_parquet(paths["optimize_front"]))
    return out


# --- the weighted score: an option, kept beside the decision ---------------------------------------
#: The criteria of the weighted score: column, better when ("low" | "high"), label. The fourth, the
#: MFPT on ``optimize.mfpt``'s roughness, counts only where every row has it, and on a log scale.
CRITERIA = (("cost_of_transport", "low", "cost of transport"),
            ("delta2", "low", "δ²"),
            ("basin_width", "high", "basin width"),
            ("mfpt", "high", "MFPT"))
#: Values of a criterion within this relative difference are ties (an optimum's delta2 sits on its
#: bound at every radius, to the solver's tolerance).
TIE = 1e-3


def _has_mfpt(rows: pd.DataFrame) -> bool:
    import numpy as np
    return len(rows) > 0 and "mfpt" in rows and bool(np.all(np.isfinite(rows["mfpt"].to_numpy(float))))


def criteria_of(rows: pd.DataFrame, weights=None) -> tuple:
    """The criteria ``rows`` are judged on: the first three, and the MFPT when every row has one
    and ``weights`` (if given) has a fourth entry."""
    use_mfpt = _has_mfpt(rows) and (weights is None or len(weights) > 3)
    return CRITERIA if use_mfpt else CRITERIA[:3]


def _criteria(rows: pd.DataFrame, criteria=CRITERIA[:3]):
    """Criteria as columns to minimise, rounded to ties (the MFPT as log10)."""
    import numpy as np
    out = []
    for column, sense, _ in criteria:
        v = rows[column].to_numpy(float)
        v = (np.log10(v) if column == "mfpt" else v) * (1.0 if sense == "low" else -1.0)
        scale = TIE * max(float(np.nanmax(np.abs(v))), 1e-300)
        out.append(np.round(v / scale) * scale)
    return np.column_stack(out)


def pareto_radii(rows: pd.DataFrame, weights=None) -> list:
    """Radii no other radius beats on every criterion; differences below TIE are ties [m]."""
    import numpy as np
    values = _criteria(rows, criteria_of(rows, weights))
    keep = []
    for i in range(len(rows)):
        dominated = any(np.all(values[j] <= values[i]) and np.any(values[j] < values[i])
                        for j in range(len(rows)) if j != i)
        if not dominated:
            keep.append(float(rows["radius"].iloc[i]))
    return keep


def recommend_radius(rows: pd.DataFrame, weights=(1.0, 1.0, 1.0)) -> tuple[float, pd.Series]:
    """Radius with the lowest weighted score; each criterion normalised to [0, 1] over the radii
    (0 = the best radius on it; ties within TIE count as equal). Four weights add the MFPT (log10)
    when every row has it. Returns (radius [m], score per radius)."""
    import numpy as np
    score = np.zeros(len(rows))
    for w, v in zip(weights, _criteria(rows, criteria_of(rows, weights)).T):
        span = np.nanmax(v) - np.nanmin(v)
        score += w * ((v - np.nanmin(v)) / span if span > 0 else np.zeros_like(v))
    scores = pd.Series(score, index=rows["radius"].to_numpy(float))
    return float(scores.idxmin()), scores


def weights_of(options) -> tuple:
    """The weighted score's weights: ``optimize.weights``, then ``optimize.mfpt.weight`` with ``mfpt``."""
    weights = tuple(float(w) for w in options.weights)
    return weights + ((float(options.mfpt.weight),) if options.mfpt is not None else ())


def radius_scores(table: pd.DataFrame, options) -> pd.DataFrame:
    """The weighted score of every radius with a feasible optimum (an option beside the decision:
    arbitrary weights, each criterion normalised over the radii swept), Pareto flags, the winner."""
    rows = table[table["status"] == "ok"].sort_values("radius")
    if len(rows) < 2:
        return pd.DataFrame(columns=["radius", "score", "pareto", "recommended", "weights", "criteria"])
    weights = weights_of(options)
    best, scores = recommend_radius(rows, weights)
    front = pareto_radii(rows, weights)
    criteria = ", ".join(c[2] for c in criteria_of(rows, weights))
    return pd.DataFrame({"radius": rows["radius"].to_numpy(float), "score": scores.to_numpy(float),
                         "pareto": [float(r) in front for r in rows["radius"]],
                         "recommended": [float(r) == best for r in rows["radius"]],
                         "weights": str(tuple(weights)), "criteria": criteria})
