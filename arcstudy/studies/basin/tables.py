"""The basin study's tables, declared once (no physics imported; composed from the shared
quantities and ``studies.tables``' helpers)."""

from __future__ import annotations

from ..tables import BASE, REASON, SHARED, table

BASIN = table("basin", "One gait: the basin of attraction's edges from the analytic map", BASE, SHARED["xi_min"], """
    xi_max        | float64 | XI | upper basin edge, pre-impact xi (above it the feet lift off)
    """, SHARED["xi_c"], """
    xi_max_reason | string  | -  | what sets the upper edge
    """, SHARED["case"], SHARED["delta2"], REASON, """
    controller    | string  | -  | with control.event: event (the basin_grid fates and the edges' checks are then the controlled loop's); else null
    xi_min_closed | float64 | XI | lower basin edge under the event feedback: the smallest pre-impact xi whose next (feedback-chosen) step completes (control.event only)
    xi_max_closed | float64 | XI | upper basin edge under the event feedback: the largest pre-impact xi whose next (feedback-chosen) step keeps the stance foot on the ground (control.event only)
    xi_max_closed_reason | string | - | what sets xi_max_closed: lift_off or slip (control.event only)
    """, symbols={"xi_max": r"$\xi_{max}$"})

BASIN_GRID = table("basin_grid", "One initial pre-impact xi iterated with the analytic map", BASE, """
    xi0      | float64 | XI | initial pre-impact xi
    fate     | string  | -  | converges | rocks_back | lifts_off | diverges
    map_iterations | int64 | -  | map iterations until the fate was known
    xi_final | float64 | XI | pre-impact xi at the last iteration
    """, REASON)

BASIN_CHECKS = table("basin_checks", "One full simulation just inside or outside a basin edge", BASE, """
    xi0        | float64 | XI | pre-impact xi of the step before the simulated one
    edge       | string  | -  | lower | upper
    side       | string  | -  | inside | outside
    predicted  | string  | -  | what the map predicts: completes | fails
    sim_status | string  | -  | the simulated step's status
    agrees     | bool    | -  | the simulation agrees with the map's prediction
    """, REASON)
