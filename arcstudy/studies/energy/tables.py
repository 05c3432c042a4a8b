"""The energy study's tables, declared once (no physics imported; composed from the shared
quantities and ``studies.tables``' helpers)."""

from __future__ import annotations

from ..energy_tables import ENERGY_MEASURE_COLUMNS
from ..tables import BASE, REASON, SHARED, table

ENERGY = table(
    "energy", "One cyclic step: actuator work and cost of transport", BASE, SHARED["xi_c"], SHARED["case"], """
    work_abs              | float64 | J      | absolute actuator work over the step, int |q'^T B Gamma| dt (consumed)
    work_net              | float64 | J      | net actuator work over the step, int q'^T B Gamma dt
    duration              | float64 | s      | duration of the step
    step_length           | float64 | m      | distance travelled by the hip over the step
    speed                 | float64 | m s^-1 | mean forward speed
    cost_of_transport     | float64 | -      | the measure in use (energy_measure; default total_power = work_abs / (M g step_length))
    cost_of_transport_net | float64 | -      | work_net / (M g step_length)
    """, ENERGY_MEASURE_COLUMNS, REASON)
