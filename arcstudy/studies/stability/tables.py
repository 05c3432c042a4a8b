"""The stability study's tables, declared once (no physics imported; composed from the shared
quantities and ``studies.tables``' helpers)."""

from __future__ import annotations

from ..tables import BASE, REASON, SHARED, STABILITY_LIMIT_COLUMNS, table

STABILITY = table(
    "stability", "One (robot, gait): the reference path's impact and its analytic Poincaré map",
    BASE[0], BASE[3], BASE[1], BASE[2], """
    th3_i                | float64 | rad | stance-leg angle just after impact
    th3_f                | float64 | rad | stance-leg angle just before impact
    delta_th3            | float64 | -   | th3' after / before impact
    contact_distance     | float64 | m   | distance between the contact points at impact, d = 2 (l - R) sin(h1/2)
    """, SHARED["impact_case"], """
    friction_required    | float64 | -   | Coulomb coefficient the impact's held feet need
    stance_impulse_share | float64 | -   | old stance foot's share of the vertical impulse
    """, *(SHARED[n] for n in ("delta_ss", "delta_sigma", "delta2", "V", "xi_c", "case", "xi_min")), """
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
