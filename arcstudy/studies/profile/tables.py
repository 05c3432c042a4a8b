"""The profile study's tables, declared once (no physics imported; composed from the shared
quantities and ``studies.tables``' helpers)."""

from __future__ import annotations

from ..tables import BASE, REASON, SHARED, table

PROFILE = table(
    "profile", "One th3 sample of the analytic solution over the step of the cycle", BASE, """
    th3      | float64 | rad          | stance-leg angle
    delta_ss | float64 | -            | delta_ss(th3) from the start of the step
    V        | float64 | XI           | V(th3) from the start of the step
    I_sigma  | float64 | kg m^2       | inertia about the contact point
    xi       | float64 | XI           | xi(th3) on the cycle (NaN without one)
    K1       | float64 | kg^2 m^4 s^-2 | dxi/dth3 = K1 + 2 K2 xi: gravity term
    K2       | float64 | -            | dxi/dth3 = K1 + 2 K2 xi: rolling term
    """, SHARED["case"], REASON,
    symbols={"th3": r"$\theta_3$", "delta_ss": r"$\delta_{ss}(\theta_3)$", "V": r"$V(\theta_3)$",
             "I_sigma": r"$I_\sigma(\theta_3)$", "xi": r"$\xi(\theta_3)$"})
