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
