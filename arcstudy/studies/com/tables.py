"""The com study's tables, declared once (no physics imported; composed from the shared
quantities and ``studies.tables``' helpers)."""

from __future__ import annotations

from ..tables import BASE, REASON, SHARED, table

COM = table("com", "One gait: CoM velocity just before and after the impact", BASE, """
    xi      | float64 | XI     | pre-impact xi at which the velocities are taken
    vx_pre  | float64 | m s^-1 | CoM horizontal velocity just before impact
    vy_pre  | float64 | m s^-1 | CoM vertical velocity just before impact
    vx_post | float64 | m s^-1 | CoM horizontal velocity just after impact
    vy_post | float64 | m s^-1 | CoM vertical velocity just after impact
    """, SHARED["impact_case"], REASON)

COM_PATH = table("com_path", "One th3 sample of the CoM path over a step", BASE, """
    th3 | float64 | rad | stance-leg angle
    x_G | float64 | m   | CoM horizontal position, from the step's origin
    y_G | float64 | m   | CoM height
    """, REASON, symbols={"th3": r"$\theta_3$", "x_G": "$x_G$", "y_G": "$y_G$"})

#: The paper's simple model beside the biped (Fig. 5 right): the com study computes it for the
#: report, which runs no physics (D211).
SIMPLE_MODEL = table(
    "simple_model", "One sample of the paper's simple model over a step: rigid legs of the robot's leg length, "
    "arc feet, all the mass at the hip", BASE, """
    th3           | float64 | rad | stance-leg angle, from +a/2 down to -a/2 (a the step angle)
    x_H           | float64 | m   | hip (= CoM) horizontal position in the step frame
    y_H           | float64 | m   | hip (= CoM) height
    pre_impact_x  | float64 | -   | unit hip velocity just before impact (th3 = -a/2), horizontal component
    pre_impact_y  | float64 | -   | unit hip velocity just before impact, vertical component (> 0: moving up)
    post_impact_x | float64 | -   | unit hip velocity just after impact (th3 = +a/2 of the next step), horizontal
    post_impact_y | float64 | -   | unit hip velocity just after impact, vertical component
    """, REASON, symbols={"th3": r"$\theta_3$", "x_H": "$x_H$", "y_H": "$y_H$"})
