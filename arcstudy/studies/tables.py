"""The tables every study writes, declared once: column names, dtypes, units and descriptions.

Physics-free on purpose (it imports only ``arcstudy.declare``): the sweep layer reads these
declarations to write each table with an explicit pyarrow schema (units in the field metadata) and
to refuse a row that breaks it, ``arcstudy schema`` documents them, and the report takes its axis
labels from them, all without importing the physics.

Every table also gets ``point`` and the sweep coordinates first and ``status``, ``error`` last
(``arcstudy.declare.Table.full_columns``).
"""

from __future__ import annotations

from ..declare import Column, Table

#: Unit of xi = sigma^2 / 2, of V and of the fixed point (sigma, angular momentum, in kg m^2 s^-1).
XI = "(kg m^2 s^-1)^2"


def _c(name: str, dtype: str, unit: str, description: str, symbol: str = "") -> Column:
    return Column(name, dtype, unit, description, symbol)


#: Columns every study's rows start with: the point's robot and gait as the physics saw them.
BASE = (
    _c("radius", "float64", "m", "foot radius R", r"foot radius $R$"),
    _c("step_angle", "float64", "rad", "angle between the legs at impact h1", r"step angle $h_1(\theta_{3f})$"),
    _c("torso_angle", "float64", "rad", "absolute torso angle at impact (calibrated when the study calibrates it)",
       "torso angle at impact"),
    _c("leg_length", "float64", "m", "leg length at impact l", r"leg length at impact $l$"),
)
#: Why a row's status is not "ok" (a physical outcome), or "" when it is.
REASON = _c("reason", "string", "-", "why the status is not ok, in words; empty when it is")

_DELTA_SS = _c("delta_ss", "float64", "-", "single-support factor of the map delta_ss(th3_f)", r"$\delta_{ss}$")
_DELTA_SIGMA = _c("delta_sigma", "float64", "-", "angular-momentum ratio across the impact",
                  r"$\delta_{\sigma}$")
_DELTA2 = _c("delta2", "float64", "-", "slope of the Poincaré map, delta_ss^2 delta_sigma^2",
             r"$\delta^2=\delta_{ss}^2\,\delta_{\sigma}^2$")
_V = _c("V", "float64", XI, "V(th3_f), the map's offset", r"$V(\theta_{3f})$")
_XI_C = _c("xi_c", "float64", XI, "fixed point of the map: pre-impact xi of the cycle", r"$\xi_c(\theta_{3f})$")
_XI_MIN = _c("xi_min", "float64", XI, "lower basin edge, pre-impact xi (below it the step is not finished)",
             r"$\xi_{min}$")
_CASE = _c("case", "string", "-", "stable | neutral | unstable | no_cycle")
_IMPACT_CASE = _c("impact_case", "string", "-", "both_stay | lift_off: which impact case is admissible")
_ENGINE = _c("engine", "string", "-", "simulator: fast (compiled) or reference (scipy)")

STABILITY = Table("stability", "One (robot, gait): the reference path's impact and its analytic Poincaré map", (
    BASE[0], BASE[3], BASE[1], BASE[2],
    _c("th3_i", "float64", "rad", "stance-leg angle just after impact"),
    _c("th3_f", "float64", "rad", "stance-leg angle just before impact"),
    _c("delta_th3", "float64", "-", "th3' after / before impact"),
    _c("contact_distance", "float64", "m", "distance between the contact points at impact, d = 2 (l - R) sin(h1/2)"),
    _IMPACT_CASE,
    _c("friction_required", "float64", "-", "Coulomb coefficient the impact needs"),
    _c("stance_impulse_share", "float64", "-", "old stance foot's share of the vertical impulse"),
    _DELTA_SS, _DELTA_SIGMA, _DELTA2, _V, _XI_C, _CASE, _XI_MIN,
    _c("xi_min_start", "float64", XI, "lower basin edge as xi just after impact (eq. 45)"),
    _c("cycle_completes", "bool", "-", "xi_c > xi_min: the cycle's own steps are completed"),
    _c("th3_crest", "float64", "rad", "where -V/delta_ss^2 peaks along the step"),
    _c("I_sigma_i", "float64", "kg m^2", "inertia about the contact point just after impact, I_sigma(th3_i)"),
    _c("I_sigma_f", "float64", "kg m^2", "inertia about the contact point just before impact, I_sigma(th3_f)"),
    REASON,
))

CALIBRATION = Table("calibration", "One robot: the torso angle at impact that gives the cycle a target xi_c", (
    BASE[0], BASE[1],
    _c("xi_target", "float64", XI, "the xi_c asked for"),
    _c("torso_angle", "float64", "rad", "torso angle at impact found (NaN when none)", "torso angle at impact"),
    _c("xi_c", "float64", XI, "xi_c of the calibrated gait", r"$\xi_c(\theta_{3f})$"),
    _CASE, _DELTA2, REASON,
))

PROFILE = Table("profile", "One th3 sample of the analytic solution over the step of the cycle", (
    *BASE,
    _c("th3", "float64", "rad", "stance-leg angle", r"$\theta_3$"),
    _c("delta_ss", "float64", "-", "delta_ss(th3) from the start of the step", r"$\delta_{ss}(\theta_3)$"),
    _c("V", "float64", XI, "V(th3) from the start of the step", r"$V(\theta_3)$"),
    _c("I_sigma", "float64", "kg m^2", "inertia about the contact point", r"$I_\sigma(\theta_3)$"),
    _c("xi", "float64", XI, "xi(th3) on the cycle (NaN without one)", r"$\xi(\theta_3)$"),
    _c("K1", "float64", "kg^2 m^4 s^-2", "dxi/dth3 = K1 + 2 K2 xi: gravity term"),
    _c("K2", "float64", "-", "dxi/dth3 = K1 + 2 K2 xi: rolling term"),
    _CASE, REASON,
))

ENERGY = Table("energy", "One cyclic step: actuator work and cost of transport", (
    *BASE, _XI_C, _CASE,
    _c("work_abs", "float64", "J", "absolute actuator work over the step, int |q'^T B Gamma| dt (consumed)"),
    _c("work_net", "float64", "J", "net actuator work over the step, int q'^T B Gamma dt"),
    _c("duration", "float64", "s", "duration of the step"),
    _c("step_length", "float64", "m", "distance travelled by the hip over the step"),
    _c("speed", "float64", "m s^-1", "mean forward speed"),
    _c("cost_of_transport", "float64", "-", "work_abs / (M g step_length)"),
    _c("cost_of_transport_net", "float64", "-", "work_net / (M g step_length)"),
    REASON,
))

COM = Table("com", "One gait: CoM velocity just before and after the impact", (
    *BASE,
    _c("xi", "float64", XI, "pre-impact xi at which the velocities are taken"),
    _c("vx_pre", "float64", "m s^-1", "CoM horizontal velocity just before impact"),
    _c("vy_pre", "float64", "m s^-1", "CoM vertical velocity just before impact"),
    _c("vx_post", "float64", "m s^-1", "CoM horizontal velocity just after impact"),
    _c("vy_post", "float64", "m s^-1", "CoM vertical velocity just after impact"),
    _IMPACT_CASE, REASON,
))

COM_PATH = Table("com_path", "One th3 sample of the CoM path over a step", (
    *BASE,
    _c("th3", "float64", "rad", "stance-leg angle", r"$\theta_3$"),
    _c("x_G", "float64", "m", "CoM horizontal position, from the step's origin", r"$x_G$"),
    _c("y_G", "float64", "m", "CoM height", r"$y_G$"),
    REASON,
))

BASIN = Table("basin", "One gait: the basin of attraction's edges from the analytic map", (
    *BASE, _XI_MIN,
    _c("xi_max", "float64", XI, "upper basin edge, pre-impact xi (above it the feet lift off)", r"$\xi_{max}$"),
    _XI_C,
    _c("xi_max_reason", "string", "-", "what sets the upper edge"),
    _CASE, _DELTA2, REASON,
))

BASIN_GRID = Table("basin_grid", "One initial pre-impact xi iterated with the analytic map", (
    *BASE,
    _c("xi0", "float64", XI, "initial pre-impact xi"),
    _c("fate", "string", "-", "converges | rocks_back | lifts_off | diverges"),
    _c("steps", "int64", "-", "map iterations until the fate was known"),
    _c("xi_final", "float64", XI, "pre-impact xi at the last iteration"),
    REASON,
))

BASIN_CHECKS = Table("basin_checks", "One full simulation just inside or outside a basin edge", (
    *BASE,
    _c("xi0", "float64", XI, "pre-impact xi of the step before the simulated one"),
    _c("edge", "string", "-", "lower | upper"),
    _c("side", "string", "-", "inside | outside"),
    _c("predicted", "string", "-", "what the map predicts: completes | fails"),
    _c("sim_status", "string", "-", "the simulated step's status"),
    _c("agrees", "bool", "-", "the simulation agrees with the map's prediction"),
    REASON,
))

SIMULATION = Table("simulation", "One simulated step of the full-order closed loop, against the analytic map", (
    *BASE, _ENGINE,
    _c("step", "int64", "-", "step number, from 0"),
    _c("t_start", "float64", "s", "time at the start of the step"),
    _c("duration", "float64", "s", "duration of the step"),
    _c("xi_start", "float64", XI, "xi just after the impact that starts the step"),
    _c("xi_sim", "float64", XI, "pre-impact xi at the end of the step, simulated", r"$\xi$ simulated"),
    _c("xi_map", "float64", XI, "pre-impact xi at the end of the step, analytic map", r"$\xi$ map"),
    _XI_C, _DELTA2,
    _c("th3_pre", "float64", "rad", "th3 just before the impact that ends the step"),
    _c("dth3_pre", "float64", "rad s^-1", "th3' just before the impact that ends the step"),
    _c("tracking_error", "float64", "-", "largest |h - h_d| over the step (rad and m mixed: a size, not a unit)"),
    _c("min_normal_force", "float64", "N", "smallest vertical ground reaction over the step"),
    _c("max_friction_ratio", "float64", "-", "largest |R_x / R_y| over the step"),
    _IMPACT_CASE,
    _c("x_origin", "float64", "m", "world x of the step's origin"),
    _c("step_status", "string", "-", "ok, or how this step ended"),
    REASON,
))

_Q = (("l1", "m", "stance leg length"), ("l2", "m", "swing leg length"),
      ("th1", "rad", "torso-to-stance-leg angle"), ("th2", "rad", "torso-to-swing-leg angle"),
      ("th3", "rad", "stance-leg angle from the vertical"))

TRAJECTORY = Table("trajectory", "One time sample of the simulated closed loop", (
    *BASE,
    _c("t", "float64", "s", "time"),
    _c("step", "int64", "-", "step number, from 0"),
    *(_c(f"q_{n}", "float64", unit, what) for n, unit, what in _Q),
    *(_c(f"dq_{n}", "float64", f"{unit} s^-1", f"rate of the {what}") for n, unit, what in _Q),
    _c("torque_knee1", "float64", "N", "stance knee force"),
    _c("torque_knee2", "float64", "N", "swing knee force"),
    _c("torque_hip1", "float64", "N m", "stance hip torque"),
    _c("torque_hip2", "float64", "N m", "swing hip torque"),
    _c("com_x", "float64", "m", "CoM horizontal position (world)"),
    _c("com_y", "float64", "m", "CoM height"),
    _c("contact_x", "float64", "m", "stance contact point (world)"),
    _c("reaction_x", "float64", "N", "horizontal ground reaction"),
    _c("reaction_y", "float64", "N", "vertical ground reaction"),
    _c("swing_height", "float64", "m", "swing leg tip height"),
    _c("err_h1", "float64", "rad", "tracking error of the interlink angle"),
    _c("err_h2", "float64", "rad", "tracking error of the torso angle"),
    _c("err_h3", "float64", "m", "tracking error of the stance leg length"),
    _c("err_h4", "float64", "m", "tracking error of the swing leg length"),
    _c("x_origin", "float64", "m", "world x of the step's origin"),
))

FLOQUET = Table("floquet", "One eigenvalue of the full-order step map at the cycle", (
    *BASE,
    _c("index", "int64", "-", "rank by decreasing modulus"),
    _c("modulus", "float64", "-", "|multiplier|"),
    _c("real", "float64", "-", "real part"),
    _c("imag", "float64", "-", "imaginary part"),
    _c("is_zero_dynamics", "bool", "-", "the multiplier that matches the analytic delta2"),
    _DELTA2, _XI_C,
    _c("fixed_point_residual", "float64", "-", "relative distance of one simulated step from the fixed point"),
    _c("eps", "float64", "-", "relative step of the central differences"),
    _ENGINE, REASON,
))

#: Every table of every built-in study, by name.
TABLES: dict[str, Table] = {t.name: t for t in (
    STABILITY, CALIBRATION, PROFILE, ENERGY, COM, COM_PATH, BASIN, BASIN_GRID, BASIN_CHECKS,
    SIMULATION, TRAJECTORY, FLOQUET)}
