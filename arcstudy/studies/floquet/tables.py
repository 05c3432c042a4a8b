"""The floquet study's tables, declared once (no physics imported; composed from the shared
quantities and ``studies.tables``' helpers)."""

from __future__ import annotations

from ..tables import BASE, REASON, SHARED, table

FLOQUET = table("floquet", "One eigenvalue of the full-order step map at the cycle", BASE, """
    index                | int64   | - | rank by decreasing modulus
    modulus              | float64 | - | |multiplier|
    real                 | float64 | - | real part
    imag                 | float64 | - | imaginary part
    is_zero_dynamics     | bool    | - | the multiplier that matches the analytic delta2
    """, SHARED["delta2"], SHARED["xi_c"], """
    fixed_point_residual | float64 | - | relative distance of one simulated step from the fixed point
    eps                  | float64 | - | relative step of the central differences
    """, SHARED["engine"], REASON)
