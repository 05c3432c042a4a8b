"""The tables every study writes, declared once: column names, dtypes, units and descriptions.

Physics-free on purpose (it imports only ``arcstudy.declare``): the sweep layer reads these
declarations to write each table with an explicit pyarrow schema (units in the field metadata) and
to refuse a row that breaks it, ``arcstudy schema`` documents them, and the report takes its axis
labels from them, all without importing the physics.

Every table also gets ``point`` and the sweep coordinates first and ``status``, ``error`` last
(``arcstudy.declare.Table.full_columns``). A column that several tables hold is a declared quantity
(``studies.quantities``): a spec here may reword its description, never its unit or dtype.
"""

from __future__ import annotations

from ..declare import Column, Table
from .quantities import QUANTITIES, XI, as_declared, quantity
from .energy_tables import COST_OF_TRANSPORT, ENERGY_MEASURE_COLUMNS


def columns(spec: str, symbols: dict[str, str] | None = None) -> tuple[Column, ...]:
    """Columns from a text table, one per line: ``name | dtype | unit | description``.

    The description is the rest of the line (it may hold ``|``); ``symbols`` gives axis-label names
    (matplotlib mathtext) by column name.
    """
    symbols = symbols or {}
    out = []
    for line in filter(None, (line.strip() for line in spec.splitlines())):
        name, dtype, unit, description = (part.strip() for part in line.split("|", 3))
        out.append(as_declared(Column(name, dtype, XI if unit == "XI" else unit, description, symbols.get(name, ""))))
    return tuple(out)


def _table(name: str, description: str, *parts: Column | tuple[Column, ...] | str,
           symbols: dict[str, str] | None = None) -> Table:
    """A table from shared columns and text-table specs (``columns``), in order."""
    cols: list[Column] = []
    for part in parts:
        cols.extend(columns(part, symbols) if isinstance(part, str) else (part,) if isinstance(part, Column) else part)
    return Table(name, description, tuple(cols))


#: Columns every study's rows start with: the point's robot and gait as the physics saw them
#: (their parameters' ``Param.column()``).
BASE = tuple(quantity(name) for name in ("radius", "step_angle", "torso_angle", "leg_length"))

#: Columns several tables share, by name: the declared quantities.
SHARED = QUANTITIES
#: Why a row's status is not "ok" (a physical outcome), or "" when it is.
REASON = SHARED["reason"]
_S = SHARED

#: The columns issue 11 adds to the stability table (friction at impact, limits along the cycle).
STABILITY_LIMIT_COLUMNS = (
    quantity("impact_modes"),
    Column("impact_solutions", "int64", "-", "number of consistent mode pairs (1 = unique; 0 = none)"),
    quantity("friction_landing"), quantity("friction_trailing"), quantity("stance_friction"),
    quantity("stance_normal_force"), quantity("clearance"),
    *(quantity(f"max_torque_{joint}") for joint in ("knee1", "knee2", "hip1", "hip2")),
    quantity("speed", "average walking speed of the cyclic step"),
)

STABILITY = _table(
    "stability", "One (robot, gait): the reference path's impact and its analytic Poincaré map",
    BASE[0], BASE[3], BASE[1], BASE[2], """
    th3_i                | float64 | rad | stance-leg angle just after impact
    th3_f                | float64 | rad | stance-leg angle just before impact
    delta_th3            | float64 | -   | th3' after / before impact
    contact_distance     | float64 | m   | distance between the contact points at impact, d = 2 (l - R) sin(h1/2)
    """, _S["impact_case"], """
    friction_required    | float64 | -   | Coulomb coefficient the impact's held feet need
    stance_impulse_share | float64 | -   | old stance foot's share of the vertical impulse
    """, *(_S[n] for n in ("delta_ss", "delta_sigma", "delta2", "V", "xi_c", "case", "xi_min")), """
    xi_min_start         | float64 | XI  | lower basin edge as xi just after impact (eq. 45)
    cycle_completes      | bool    | -   | xi_c > xi_min: the cycle's own steps are completed
    th3_crest            | float64 | rad | where -V/delta_ss^2 peaks along the step
    I_sigma_i            | float64 | kg m^2 | inertia about the contact point just after impact, I_sigma(th3_i)
    I_sigma_f            | float64 | kg m^2 | inertia about the contact point just before impact, I_sigma(th3_f)
    """, REASON, STABILITY_LIMIT_COLUMNS, """
    controller            | string  | -   | with a control: section, fixed, renormalised or event; else null
    closed_loop_map       | float64 | -   | d xi_k+1 / d xi_k of the controlled loop at the cycle, analytic map (control: only)
    closed_loop_parameter | float64 | -   | the closed loop's other eigenvalue, of the event law's parameter (control.event only)
    closed_loop_sim       | float64 | -   | d xi_1 / d xi_0 of the controlled full simulation (control: only)
    closed_loop_sim_parameter | float64 | - | the parameter's eigenvalue in the full simulation: ratio of its successive deviations along a run (0 for a middle parameter; control.event only)
    xi_min_closed         | float64 | XI  | lower basin edge of the controlled loop, pre-impact xi (0: none down to 1e-6 xi_c; control: only)
    xi_max_closed         | float64 | XI  | upper basin edge of the controlled loop: above it the next step lifts off or slips (control: only)
    parameter_low         | float64 | -   | smallest value the event law chooses over the controlled loop's basin (xi_min_closed ... xi_max_closed, or 2 xi_c), in its unit
    parameter_high        | float64 | -   | largest value the event law chooses over the basin, in its unit
    saturated_share       | float64 | -   | share of those xi whose value is clipped to the feasible range
    feasible_low          | float64 | -   | low end of the parameter's feasible range (the limits along the cyclic stance), in its unit
    feasible_high         | float64 | -   | high end of the parameter's feasible range, in its unit
    """)

CALIBRATION = _table(
    "calibration", "One robot: the torso angle at impact that gives the cycle a target xi_c",
    BASE[0], BASE[1], """
    xi_target   | float64 | XI  | the xi_c asked for
    torso_angle | float64 | rad | torso angle at impact found (NaN when none)
    xi_c        | float64 | XI  | xi_c of the calibrated gait
    speed_target | float64 | m s^-1 | the cycle speed asked for (calibrate_speed; NaN when calibrating to xi_c)
    speed        | float64 | m s^-1 | average walking speed of the calibrated cycle: step length / step duration
    """, _S["case"], _S["delta2"], REASON,
    symbols={"torso_angle": "torso angle at impact", "xi_c": r"$\xi_c(\theta_{3f})$"})

PROFILE = _table(
    "profile", "One th3 sample of the analytic solution over the step of the cycle", BASE, """
    th3      | float64 | rad          | stance-leg angle
    delta_ss | float64 | -            | delta_ss(th3) from the start of the step
    V        | float64 | XI           | V(th3) from the start of the step
    I_sigma  | float64 | kg m^2       | inertia about the contact point
    xi       | float64 | XI           | xi(th3) on the cycle (NaN without one)
    K1       | float64 | kg^2 m^4 s^-2 | dxi/dth3 = K1 + 2 K2 xi: gravity term
    K2       | float64 | -            | dxi/dth3 = K1 + 2 K2 xi: rolling term
    """, _S["case"], REASON,
    symbols={"th3": r"$\theta_3$", "delta_ss": r"$\delta_{ss}(\theta_3)$", "V": r"$V(\theta_3)$",
             "I_sigma": r"$I_\sigma(\theta_3)$", "xi": r"$\xi(\theta_3)$"})

ENERGY = _table(
    "energy", "One cyclic step: actuator work and cost of transport", BASE, _S["xi_c"], _S["case"], """
    work_abs              | float64 | J      | absolute actuator work over the step, int |q'^T B Gamma| dt (consumed)
    work_net              | float64 | J      | net actuator work over the step, int q'^T B Gamma dt
    duration              | float64 | s      | duration of the step
    step_length           | float64 | m      | distance travelled by the hip over the step
    speed                 | float64 | m s^-1 | mean forward speed
    cost_of_transport     | float64 | -      | the measure in use (energy_measure; default total_power = work_abs / (M g step_length))
    cost_of_transport_net | float64 | -      | work_net / (M g step_length)
    """, ENERGY_MEASURE_COLUMNS, REASON)

COM = _table("com", "One gait: CoM velocity just before and after the impact", BASE, """
    xi      | float64 | XI     | pre-impact xi at which the velocities are taken
    vx_pre  | float64 | m s^-1 | CoM horizontal velocity just before impact
    vy_pre  | float64 | m s^-1 | CoM vertical velocity just before impact
    vx_post | float64 | m s^-1 | CoM horizontal velocity just after impact
    vy_post | float64 | m s^-1 | CoM vertical velocity just after impact
    """, _S["impact_case"], REASON)

COM_PATH = _table("com_path", "One th3 sample of the CoM path over a step", BASE, """
    th3 | float64 | rad | stance-leg angle
    x_G | float64 | m   | CoM horizontal position, from the step's origin
    y_G | float64 | m   | CoM height
    """, REASON, symbols={"th3": r"$\theta_3$", "x_G": "$x_G$", "y_G": "$y_G$"})

BASIN = _table("basin", "One gait: the basin of attraction's edges from the analytic map", BASE, _S["xi_min"], """
    xi_max        | float64 | XI | upper basin edge, pre-impact xi (above it the feet lift off)
    """, _S["xi_c"], """
    xi_max_reason | string  | -  | what sets the upper edge
    """, _S["case"], _S["delta2"], REASON, """
    controller    | string  | -  | with control.event: event (the basin_grid fates and the edges' checks are then the controlled loop's); else null
    xi_min_closed | float64 | XI | lower basin edge under the event feedback: the smallest pre-impact xi whose next (feedback-chosen) step completes (control.event only)
    xi_max_closed | float64 | XI | upper basin edge under the event feedback: the largest pre-impact xi whose next (feedback-chosen) step keeps the stance foot on the ground (control.event only)
    xi_max_closed_reason | string | - | what sets xi_max_closed: lift_off or slip (control.event only)
    """, symbols={"xi_max": r"$\xi_{max}$"})

BASIN_GRID = _table("basin_grid", "One initial pre-impact xi iterated with the analytic map", BASE, """
    xi0      | float64 | XI | initial pre-impact xi
    fate     | string  | -  | converges | rocks_back | lifts_off | diverges
    map_iterations | int64 | -  | map iterations until the fate was known
    xi_final | float64 | XI | pre-impact xi at the last iteration
    """, REASON)

BASIN_CHECKS = _table("basin_checks", "One full simulation just inside or outside a basin edge", BASE, """
    xi0        | float64 | XI | pre-impact xi of the step before the simulated one
    edge       | string  | -  | lower | upper
    side       | string  | -  | inside | outside
    predicted  | string  | -  | what the map predicts: completes | fails
    sim_status | string  | -  | the simulated step's status
    agrees     | bool    | -  | the simulation agrees with the map's prediction
    """, REASON)

SIMULATION = _table(
    "simulation", "One simulated step of the full-order closed loop, against the analytic map",
    BASE, _S["engine"], """
    step               | int64   | -        | step number, from 0
    t_start            | float64 | s        | time at the start of the step
    duration           | float64 | s        | duration of the step
    xi_start           | float64 | XI       | xi just after the impact that starts the step
    xi_sim             | float64 | XI       | pre-impact xi at the end of the step, simulated
    xi_map             | float64 | XI       | pre-impact xi at the end of the step, analytic map
    """, _S["xi_c"], _S["delta2"], """
    th3_pre            | float64 | rad      | th3 just before the impact that ends the step
    dth3_pre           | float64 | rad s^-1 | th3' just before the impact that ends the step
    tracking_error     | float64 | -        | largest |h - h_d| over the step (rad and m mixed: a size, not a unit)
    min_normal_force   | float64 | N        | smallest vertical ground reaction over the step
    max_friction_ratio | float64 | -        | largest |R_x / R_y| over the step
    scuff_depth        | float64 | m        | deepest dip of the swing foot below the ground under it (0: none)
    scuff_duration     | float64 | s        | how long the swing foot was below the ground under it
    """, _S["impact_case"], """
    x_origin           | float64 | m        | world x of the step's origin
    ground_height      | float64 | m        | height of the level this step lands on, above its stance foot's ground
    y_origin           | float64 | m        | height of the stance foot's ground above the first step's
    step_status        | string  | -        | ok, or how this step ended
    controller         | string  | -        | with a control: section, fixed, renormalised or event; else null
    retimed            | bool    | -        | the step's path was re-timed from its post-impact state (control: only)
    parameter          | float64 | -        | the value the event law chose for the step's path parameter, in its unit (control.event only)
    saturated          | bool    | -        | the law's value was clipped to the feasible range (control.event only)
    xi_predicted       | float64 | XI       | the law's predicted pre-impact xi (of the step after, with preview) (control.event only)
    step_length        | float64 | m        | advance of the contact point over the step (the next step's x_origin minus this one's; the last step: the path's)
    """, COST_OF_TRANSPORT, ENERGY_MEASURE_COLUMNS, REASON, symbols={"xi_sim": r"$\xi$ simulated", "xi_map": r"$\xi$ map"})

TRAJECTORY = _table("trajectory", "One time sample of the simulated closed loop", BASE, """
    t            | float64 | s        | time
    step         | int64   | -        | step number, from 0
    q_l1         | float64 | m        | stance leg length
    q_l2         | float64 | m        | swing leg length
    q_th1        | float64 | rad      | torso-to-stance-leg angle
    q_th2        | float64 | rad      | torso-to-swing-leg angle
    q_th3        | float64 | rad      | stance-leg angle from the vertical
    dq_l1        | float64 | m s^-1   | rate of the stance leg length
    dq_l2        | float64 | m s^-1   | rate of the swing leg length
    dq_th1       | float64 | rad s^-1 | rate of the torso-to-stance-leg angle
    dq_th2       | float64 | rad s^-1 | rate of the torso-to-swing-leg angle
    dq_th3       | float64 | rad s^-1 | rate of the stance-leg angle
    torque_knee1 | float64 | N        | stance knee force
    torque_knee2 | float64 | N        | swing knee force
    torque_hip1  | float64 | N m      | stance hip torque
    torque_hip2  | float64 | N m      | swing hip torque
    com_x        | float64 | m        | CoM horizontal position (world)
    com_y        | float64 | m        | CoM height
    contact_x    | float64 | m        | stance contact point (world)
    reaction_x   | float64 | N        | horizontal ground reaction
    reaction_y   | float64 | N        | vertical ground reaction
    swing_height | float64 | m        | swing foot's lowest point above the ground (the leg tip when the leg is vertical)
    err_h1       | float64 | rad      | tracking error of the interlink angle
    err_h2       | float64 | rad      | tracking error of the torso angle
    err_h3       | float64 | m        | tracking error of the stance leg length
    err_h4       | float64 | m        | tracking error of the swing leg length
    x_origin     | float64 | m        | world x of the step's origin
""")

FLOQUET = _table("floquet", "One eigenvalue of the full-order step map at the cycle", BASE, """
    index                | int64   | - | rank by decreasing modulus
    modulus              | float64 | - | |multiplier|
    real                 | float64 | - | real part
    imag                 | float64 | - | imaginary part
    is_zero_dynamics     | bool    | - | the multiplier that matches the analytic delta2
    """, _S["delta2"], _S["xi_c"], """
    fixed_point_residual | float64 | - | relative distance of one simulated step from the fixed point
    eps                  | float64 | - | relative step of the central differences
    """, _S["engine"], REASON)

#: Every table of every built-in study, by name.
TABLES: dict[str, Table] = {t.name: t for t in (
    STABILITY, CALIBRATION, PROFILE, ENERGY, COM, COM_PATH, BASIN, BASIN_GRID, BASIN_CHECKS,
    SIMULATION, TRAJECTORY, FLOQUET)}
