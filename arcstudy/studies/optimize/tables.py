"""Declarations of the optimize study's tables (no physics imported: ``arcstudy --help`` stays fast)."""

from __future__ import annotations

import math

from ...declare import Column, Table
from ...model.params import MAX_PATH_DEGREE, PATH_OUTPUTS
from ..energy_tables import COST_OF_TRANSPORT, ENERGY_MEASURE_COLUMNS, JOINT_WORK_COLUMNS
from ..terrain.tables import TERRAIN
from ..quantities import quantity
from ..tables import STABILITY_LIMIT_COLUMNS

#: Design variables, one column each (the optimum's value, fixed or free) [unit].
VARIABLE_UNITS = {
    "final_slope_h1": ("rad/rad", "dh1/dth3 just before impact (interlink angle)"),
    "final_slope_torso": ("rad/rad", "dh2/dth3 just before impact (torso angle)"),
    "final_slope_l1": ("m/rad", "dl1/dth3 just before impact (stance leg)"),
    "final_slope_l2": ("m/rad", "dl2/dth3 just before impact (swing leg)"),
    "stance_extension": ("m", "stance leg length at th3 = 0 minus leg length at impact"),
    "swing_retraction": ("m", "leg length at impact minus swing leg length at th3 = 0"),
    "torso_mid_ratio": ("-", "torso angle at th3 = 0 over torso angle at impact"),
    "torso_angle": ("rad", "absolute torso angle at impact"),
    "step_angle": ("rad", "interlink angle at impact"),
}
#: The path's higher-degree coefficients, one column each up to the largest degree (NaN when the
#: path has fewer): ``extra_<output>_<k>`` is ``gait.extra_coefficients[output][k - 1]``.
EXTRA_COLUMNS = tuple(
    Column(f"extra_{name}_{k}", "float64", unit,
           f"optimum: coefficient of the degree-{k + 4} term B_{k - 1} of the {what} path (NaN: none)")
    for name, unit, what in PATH_OUTPUTS for k in range(1, MAX_PATH_DEGREE - 3))

#: The optimum's metrics: four of the map and basin, then the stability table's limit columns
#: (declared once, in ``studies.tables``), in this order.
_LIMITS = {column.name: column for column in STABILITY_LIMIT_COLUMNS}
_METRICS = (
    quantity("cost_of_transport", COST_OF_TRANSPORT.description + " on the cycle (4001 th3 points)"),
    *ENERGY_MEASURE_COLUMNS,
    *JOINT_WORK_COLUMNS,
    quantity("delta2", "slope of the Poincaré map"),
    quantity("xi_c", "pre-impact xi of the cycle"),
    Column("basin_width", "float64", "-", "(xi_max - xi_min) / xi_c: relative width of the basin"),
    *(_LIMITS[name] for name in ("friction_landing", "friction_trailing", "impact_modes", "stance_friction",
                                 "stance_normal_force", "clearance", "max_torque_knee1", "max_torque_knee2",
                                 "max_torque_hip1", "max_torque_hip2", "speed")),
)


def _metric_columns(prefix: str, what: str) -> tuple:
    return tuple(Column(prefix + c.name, c.dtype, c.unit, f"{what}: {c.description}") for c in _METRICS)


#: With ``optimize.mfpt``: each gait's mean first passage time on that roughness, by the terrain
#: study's chain (its ``height_std`` and ``lambda2`` declarations).
_TERRAIN = {column.name: column for column in TERRAIN.columns}
_MFPT = (
    _TERRAIN["height_std"],
    Column("mfpt", "float64", "steps", "optimum: expected steps to a fall on random ground (Markov chain; 1e12: never)"),
    _TERRAIN["lambda2"],
    Column("paper_mfpt", "float64", "steps", "paper's path (the gait's own friction): expected steps to a fall"),
    Column("paper_lambda2", "float64", "-", f"paper's path: {_TERRAIN['lambda2'].description}"),
    Column("mfpt_seconds", "float64", "s", "wall time of the optimum's Markov chain (mesh and solve)"),
)

RADIUS = quantity("radius")
LEG_LENGTH = quantity("leg_length", "leg length at impact")
FRICTION = quantity("friction")

OPTIMIZE = Table("optimize", "One optimised reference path per point, next to the paper's path", (
    RADIUS,
    quantity("step_angle", "interlink angle at impact of the optimum"),
    quantity("torso_angle", "absolute torso angle at impact of the optimum"),
    LEG_LENGTH,
    FRICTION,
    Column("objective", "string", "-", "what was minimised"),
    Column("objective_value", "float64", "-", "objective at the optimum as the optimiser saw it (48 nodes; |power| smoothed by 0.02 W)"),
    *_metric_columns("", "optimum"),
    *_metric_columns("paper_", "paper's path (calibrated torso)"),
    Column("paper_feasible", "bool", "-", "the paper's path respects every limit"),
    Column("paper_violations", "string", "-", "the limits the paper's path violates, comma-separated"),
    *_MFPT,
    # step_angle and torso_angle are the leading columns
    *(Column(name, "float64", unit, f"optimum: {text}") for name, (unit, text) in VARIABLE_UNITS.items()
      if name not in ("step_angle", "torso_angle")),
    Column("degree", "int64", "-", "polynomial degree of the optimum's path (4: quartic)"),
    *EXTRA_COLUMNS,
    Column("free", "string", "-", "the free parameter groups, comma-separated"),
    Column("converged", "bool", "-", "the solver reported success for the winning start"),
    Column("iterations", "int64", "-", "solver iterations of the winning start"),
    Column("evaluations", "int64", "-", "design evaluations over every start"),
    Column("starts", "int64", "-", "starts run"),
    Column("starts_feasible", "int64", "-", "starts that ended feasible"),
    Column("best_start", "int64", "-", "winning start (0 = the paper's design, -1 = it, unchanged)"),
    Column("active_constraints", "string", "-", "constraints (and bounds) active at the optimum"),
    Column("kkt_residual", "float64", "-", "||grad f - sum lambda grad c||_inf of the scaled problem, multipliers by NNLS"),
    Column("max_violation", "float64", "-", "largest constraint violation (scaled) at the optimum"),
    Column("seconds", "float64", "s", "wall time of the optimisation"),
    Column("sim_checked", "bool", "-", "the full simulation agrees with the map and respects every limit"),
    quantity("sim_status", "how the check's simulation ended"),
    Column("sim_steps", "int64", "-", "steps simulated"),
    Column("sim_map_error", "float64", "-", "max |xi_sim - xi_c| / xi_c over the simulated steps"),
    Column("sim_max_friction", "float64", "-", "max friction ratio over every sample and the impact"),
    Column("sim_min_normal_force", "float64", "-", "min R_y / (M g) over every sample"),
    Column("sim_min_clearance", "float64", "m", "min swing-foot height over the clearance window, every step"),
    Column("sim_work_actuator_abs", "float64", "J", "sum_j int |P_j| dt of one simulated step from the cycle "
                                                    "(5 kHz samples): the analytic work_actuator_abs, independently"),
    quantity("reason", "why the point is not ok, or what the check found"),
))

OPTIMIZE_PATH = Table("optimize_path", "h_d(th3) of the optimum and of the paper's path", (
    RADIUS, LEG_LENGTH, FRICTION,
    Column("path", "string", "-", "optimum | paper"),
    quantity("th3", "stance-leg angle"),
    Column("h1", "float64", "rad", "interlink angle th2 - th1"),
    Column("torso", "float64", "rad", "absolute torso angle"),
    Column("l1", "float64", "m", "stance leg length"),
    Column("l2", "float64", "m", "swing leg length"),
    quantity("swing_height", "swing foot's lowest point above the ground"),
    quantity("reason", "why the point is not ok"),
))

_BY_NAME = {c.name: c for c in _METRICS}
#: The front's metric columns (``studies.optimize.front.FRONT_METRICS``, in that order).
_FRONT_METRICS = ("cost_of_transport", "energy_measure", "work_total_power", "work_actuator_abs", "work_positive",
                  "work_negative", "work_electrical", "cot_total_power", "cot_actuator_abs", "cot_positive_work",
                  "cot_electrical", "delta2", "xi_c", "basin_width", "friction_landing", "friction_trailing",
                  "impact_modes", "stance_friction", "stance_normal_force", "clearance", "max_torque_knee1",
                  "max_torque_knee2", "max_torque_hip1", "max_torque_hip2", "speed")
REQUIRED_MFPT = Column("required_mfpt", "float64", "steps", "the MFPT the gait was required to reach (optimize.require.mfpt)")
ROUGHNESS = Column("height_std", "float64", "m", "standard deviation of the landing heights of the requirement")

OPTIMIZE_FRONT = Table("optimize_front", "Per radius and required MFPT: the cheapest gait that meets it, checked by Monte Carlo", (
    RADIUS, LEG_LENGTH, FRICTION, REQUIRED_MFPT, ROUGHNESS,
    Column("mfpt_markov", "float64", "steps", "the gait's MFPT by the smooth surrogate chain the optimiser constrains "
                                              "(analysis.mfpt_surrogate)"),
    Column("mfpt_mc", "float64", "steps", "Monte Carlo MFPT of the gait (optimize.require.runs walks; inf: none fell)"),
    Column("mfpt_mc_low", "float64", "steps", "lower end of its 95 % profile-likelihood interval"),
    Column("mfpt_mc_high", "float64", "steps", "upper end of its 95 % interval (inf: only a lower bound)"),
    Column("mc_falls", "int64", "-", "Monte Carlo walks that fell"),
    Column("mc_steps", "int64", "-", "steps the Monte Carlo walks completed"),
    Column("mc_failures", "string", "-", "the falls the Monte Carlo saw, name:count"),
    *(_BY_NAME[name] for name in _FRONT_METRICS),
    Column("converged", "bool", "-", "the solver reported success"),
    Column("iterations", "int64", "-", "solver iterations"),
    Column("max_violation", "float64", "-", "largest constraint violation (scaled) at the optimum"),
    Column("active_constraints", "string", "-", "constraints (and bounds) active at the optimum"),
    Column("seconds", "float64", "s", "wall time of the optimisation"),
    Column("reason", "string", "-", "why the point is not ok, or what its checks found"),
))

#: Written once per sweep from ``optimize_front`` (``studies.optimize.front.decision``), not per point.
DECISION = Table("decision", "Per required MFPT and roughness: the cheapest foot radius whose gait meets it", (
    REQUIRED_MFPT, ROUGHNESS,
    Column("energy_measure", "string", "-", "the measure of cost_of_transport"),
    Column("radius", "float64", "m", "the cheapest radius that meets the requirement (NaN: none does)"),
    Column("cost_of_transport", "float64", "-", "its cost of transport"),
    Column("mfpt_markov", "float64", "steps", "its gait's MFPT by the surrogate chain"),
    Column("mfpt_mc", "float64", "steps", "its gait's MFPT by Monte Carlo"),
    Column("runner_up_radius", "float64", "m", "the next cheapest radius that meets it"),
    Column("runner_up_cost", "float64", "-", "its cost of transport"),
    Column("feasible_radii", "int64", "-", "radii that meet the requirement"),
    Column("costs", "string", "-", "every radius's cost of transport at this requirement (or why it has none)"),
))

#: Written once per sweep from ``optimize`` (``studies.optimize.front.radius_scores``).
RADIUS_SCORES = Table("radius_scores", "The weighted score of each radius (an option: weights nobody chose)", (
    RADIUS,
    Column("score", "float64", "-", "sum of weight x criterion normalised to [0, 1] over the radii (0 = best)"),
    Column("pareto", "bool", "-", "no other radius beats it on every criterion"),
    Column("recommended", "bool", "-", "the lowest score"),
    Column("weights", "string", "-", "the weights (optimize.weights, then optimize.mfpt.weight)"),
    Column("criteria", "string", "-", "the criteria scored"),
))

TABLES = (OPTIMIZE, OPTIMIZE_PATH, OPTIMIZE_FRONT)

def gait_overrides(row: dict) -> dict:
    """The ``gait:`` section (YAML-ready) of an optimize row: any other study can then simulate or
    sweep the optimised gait (``friction: null`` for an unlimited coefficient)."""
    slopes = [float(row[f"final_slope_{k}"]) for k in ("h1", "torso", "l1", "l2")]
    mu = float(row["friction"])
    return {"step_angle": float(row["step_angle"]), "torso_angle": float(row["torso_angle"]),
            "final_slopes": slopes, "stance_extension": float(row["stance_extension"]),
            "swing_retraction": float(row["swing_retraction"]),
            "torso_mid_ratio": float(row["torso_mid_ratio"]),
            "extra_coefficients": extra_coefficients(row),
            "friction": mu if math.isfinite(mu) else None}


def _extra_name(output: int, k: int) -> str:
    """Column of ``extra_coefficients[output][k]`` (k from 0)."""
    return f"extra_{PATH_OUTPUTS[output][0]}_{k + 1}"


def extra_columns(extra) -> dict:
    """The ``EXTRA_COLUMNS`` of a gait's ``extra_coefficients`` (NaN past its degree)."""
    return {_extra_name(i, k): (float(extra[i][k]) if extra and k < len(extra[i]) else math.nan)
            for i in range(len(PATH_OUTPUTS)) for k in range(MAX_PATH_DEGREE - 4)}


def extra_coefficients(row: dict) -> list:
    """``gait.extra_coefficients`` of an optimize row (``extra_columns`` inverted): 4 lists (h1,
    torso, l1, l2), or [] for a quartic (or a table written before these columns existed)."""
    rows = []
    for i in range(len(PATH_OUTPUTS)):
        values = [row.get(_extra_name(i, k)) for k in range(MAX_PATH_DEGREE - 4)]
        rows.append([float(v) for v in values if v is not None and not math.isnan(float(v))])
    return rows if rows[0] else []
