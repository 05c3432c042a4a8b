"""The simulation study's tables, declared once (no physics imported; composed from the shared
quantities and ``studies.tables``' helpers)."""

from __future__ import annotations

from ..energy_tables import COST_OF_TRANSPORT, ENERGY_MEASURE_COLUMNS
from ..tables import BASE, REASON, SHARED, table

SIMULATION = table(
    "simulation", "One simulated step of the full-order closed loop, against the analytic map",
    BASE, SHARED["engine"], """
    step               | int64   | -        | step number, from 0
    t_start            | float64 | s        | time at the start of the step
    duration           | float64 | s        | duration of the step
    xi_start           | float64 | XI       | xi just after the impact that starts the step
    xi_sim             | float64 | XI       | pre-impact xi at the end of the step, simulated
    xi_map             | float64 | XI       | pre-impact xi at the end of the step, analytic map
    """, SHARED["xi_c"], SHARED["delta2"], """
    th3_pre            | float64 | rad      | th3 just before the impact that ends the step
    dth3_pre           | float64 | rad s^-1 | th3' just before the impact that ends the step
    tracking_error     | float64 | -        | largest |h - h_d| over the step (rad and m mixed: a size, not a unit)
    min_normal_force   | float64 | N        | smallest vertical ground reaction over the step
    max_friction_ratio | float64 | -        | largest |R_x / R_y| over the step
    scuff_depth        | float64 | m        | deepest dip of the swing foot below the ground under it (0: none)
    scuff_duration     | float64 | s        | how long the swing foot was below the ground under it
    """, SHARED["impact_case"], """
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

TRAJECTORY = table("trajectory", "One time sample of the simulated closed loop", BASE, """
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
