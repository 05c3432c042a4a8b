"""The quantities that several tables hold, declared once: name, dtype, unit, meaning, symbol.

A table composes its columns from these (``quantity("xi_c")``, or ``quantity("xi_c", "optimum:
pre-impact xi of the cycle")`` to reword the description for that table); a text-table spec of
``studies.tables.columns`` that names one takes its unit, dtype and symbol from here and may only
reword the description. A name means one thing in every table, in one unit and one dtype
(``tests/test_quantities.py`` checks every registered table), so a table may say more about a
quantity but never redefine it. The point's robot and gait columns are their parameters'
``Param.column()``.

Physics-free: it imports the declarations only.
"""

from __future__ import annotations

from dataclasses import replace

from ..declare import Column
from ..model.params import GAIT, ROBOT

#: Unit of xi = sigma^2 / 2, of V and of the fixed point (sigma, angular momentum, in kg m^2 s^-1).
XI = "(kg m^2 s^-1)^2"

_PARAMS = {param.key: param for param in (*ROBOT, *GAIT)}


def _param(key: str, description: str) -> Column:
    """A robot or gait parameter's column (``Param.column()``: its unit and symbol), described."""
    return replace(_PARAMS[key].column(), description=description)


def _declared(spec: str) -> dict[str, Column]:
    out = {}
    for line in filter(None, (line.strip() for line in spec.splitlines())):
        name, dtype, unit, description = (part.strip() for part in line.split("|", 3))
        out[name] = Column(name, dtype, XI if unit == "XI" else unit, description)
    return out


#: Every quantity that more than one table holds, by name.
QUANTITIES: dict[str, Column] = {
    # the point as the physics saw it
    "radius": _param("radius", "foot radius R"),
    "step_angle": _param("step_angle", "angle between the legs at impact h1"),
    "torso_angle": _param("torso_angle", "absolute torso angle at impact (calibrated when the study calibrates it)"),
    "leg_length": _param("leg_length", "leg length at impact l"),
    **_declared("""
    reason              | string  | -        | why the status is not ok, in words; empty when it is
    case                | string  | -        | stable | neutral | unstable | no_cycle
    impact_case         | string  | -        | both_stay | lift_off (held landing foot; trailing foot held or lifting), else the landing/trailing mode pair
    engine              | string  | -        | simulator: fast (compiled) or mujoco (soft contact)
    delta_ss            | float64 | -        | single-support factor of the map delta_ss(th3_f)
    delta_sigma         | float64 | -        | angular-momentum ratio across the impact
    delta2              | float64 | -        | slope of the Poincaré map, delta_ss^2 delta_sigma^2
    V                   | float64 | XI       | V(th3_f), the map's offset
    xi_c                | float64 | XI       | fixed point of the map: pre-impact xi of the cycle
    xi_min              | float64 | XI       | lower basin edge, pre-impact xi (below it the step is not finished)
    push_std            | float64 | N s      | standard deviation of the horizontal impulse at the hip at each step's start (0: none)
    step_down_max       | float64 | m        | largest single step down followed by survive_steps level steps
    step_down_failure   | string  | -        | the fall just beyond the step-down limit, ok if max_height survives
    xi_min_closed       | float64 | XI       | lower basin edge under the control: section's event feedback, pre-impact xi (0: none down to 1e-6 xi_c)
    xi_max_closed       | float64 | XI       | upper basin edge under the event feedback, pre-impact xi: above it the next, feedback-chosen step lifts off or slips
    xi                  | float64 | XI       | xi = sigma^2 / 2, pre-impact unless said otherwise
    xi0                 | float64 | XI       | pre-impact xi a run of the map or a simulation starts from
    th3                 | float64 | rad      | stance-leg angle
    speed               | float64 | m s^-1   | average walking speed: step length / step duration
    step_length         | float64 | m        | advance over one step (of the contact point, equally of the hip, on a cycle)
    duration            | float64 | s        | duration of the step
    cost_of_transport   | float64 | -        | work of the energy measure in use (energy_measure) over the step / (M g step length)
    impact_modes        | string  | -        | contact modes at impact, landing/trailing foot: stick | slide | lift each
    friction_landing    | float64 | -        | |Ix|/Iy of the landing foot's impulse
    friction_trailing   | float64 | -        | |Ix|/Iy of the trailing (old stance) foot's impulse; 0 when it lifts
    stance_friction     | float64 | -        | max |R_x|/R_y along the cyclic step
    stance_normal_force | float64 | -        | min R_y / (M g) along the cyclic step
    clearance           | float64 | m        | min swing-foot height over th3 in [0.8 th3_f, 0.8 th3_i]
    torque_knee1        | float64 | N        | stance knee actuator force at a sample
    torque_knee2        | float64 | N        | swing knee actuator force at a sample
    torque_hip1         | float64 | N m      | stance hip torque at a sample
    torque_hip2         | float64 | N m      | swing hip torque at a sample
    max_torque_knee1    | float64 | N        | max |force| of the stance knee actuator along the cyclic step
    max_torque_knee2    | float64 | N        | max |force| of the swing knee actuator along the cyclic step
    max_torque_hip1     | float64 | N m      | max |torque| of hip 1 along the cyclic step
    max_torque_hip2     | float64 | N m      | max |torque| of hip 2 along the cyclic step
    friction            | float64 | -        | Coulomb coefficient imposed (inf = no limit)
    step                | int64   | -        | step number, from 0
    x_origin            | float64 | m        | world x of the step's origin
    ground_height       | float64 | m        | height of the level a step lands on, above its stance foot's ground
    step_status         | string  | -        | ok, or how this step ended
    sim_status          | string  | -        | how the simulation ended
    swing_height        | float64 | m        | height of the swing foot's lowest point above the ground
    height_std          | float64 | m        | standard deviation of the landing heights
    lambda2             | float64 | -        | largest eigenvalue of the chain's transient block
    run                 | int64   | -        | index of the walk (its random stream is (seed, point, roughness, run))
    steps               | int64   | -        | steps completed without a fall
    map_iterations      | int64   | -        | iterations of the analytic map
    scuff_depth         | float64 | m        | deepest dip of the swing foot below the ground under it in a step (0: none)
    scuff_duration      | float64 | s        | how long the swing foot was below the ground under it in that step
    xi_pre              | float64 | XI       | pre-impact xi at the end of a step
    max_friction_ratio  | float64 | -        | largest |R_x / R_y| of the stance foot's ground reaction
    setting             | int64   | -        | index of the MuJoCo setting in soft_contact.settings
    double_support      | float64 | s        | time both feet touch after a touchdown (MuJoCo's soft contact; 0 in the rigid model)
    slip                | float64 | m        | largest slip of the stance foot from rolling within a step (MuJoCo)
    controller          | string  | -        | how each step's path is chosen (control:): fixed, renormalised (re-timed), event (feedback) or library (gait switching); null without a control: section
    information         | string  | -        | what the controller knows: none, proprioceptive or preview (the height of the step it plans)
    parameter_low       | float64 | -        | smallest value the event law's parameter takes, in its own unit
    parameter_high      | float64 | -        | largest value the event law's parameter takes, in its own unit
    saturated_share     | float64 | -        | share of the event law's updates clipped to the parameter's feasible range
    mfpt                | float64 | steps    | expected steps to a fall on random ground (Markov chain)
    """),
}
_SYMBOLS = {"delta_ss": r"$\delta_{ss}$", "delta_sigma": r"$\delta_{\sigma}$",
            "delta2": r"$\delta^2=\delta_{ss}^2\,\delta_{\sigma}^2$", "V": r"$V(\theta_{3f})$",
            "xi_c": r"$\xi_c(\theta_{3f})$", "xi_min": r"$\xi_{min}$", "th3": r"$\theta_3$"}
QUANTITIES.update({name: replace(QUANTITIES[name], symbol=symbol) for name, symbol in _SYMBOLS.items()})


def quantity(name: str, description: str | None = None, symbol: str | None = None) -> Column:
    """The declared quantity ``name``, its description (or symbol) reworded for one table."""
    column = QUANTITIES[name]
    changes = {key: value for key, value in (("description", description), ("symbol", symbol)) if value}
    return replace(column, **changes) if changes else column


def as_declared(column: Column) -> Column:
    """``column`` with its quantity's unit, dtype and symbol when its name is a declared quantity;
    ValueError if it states another unit or dtype (a table may reword a quantity, not redefine it)."""
    declared = QUANTITIES.get(column.name)
    if declared is None:
        return column
    if (column.unit, column.dtype) != (declared.unit, declared.dtype):
        raise ValueError(f"column {column.name!r}: {column.dtype} [{column.unit}] is not the declared quantity's "
                         f"{declared.dtype} [{declared.unit}] ({declared.description}); rename the column "
                         "if it is another quantity")
    return replace(column, symbol=column.symbol or declared.symbol)


def _register_issue20() -> None:
    """The energy measures and the front's quantities (declared together in ``studies.energy_tables``)."""
    from .energy_tables import ISSUE20_QUANTITIES

    for column in ISSUE20_QUANTITIES:
        QUANTITIES.setdefault(column.name, column)


_register_issue20()
