"""The calibration study's tables, declared once (no physics imported; composed from the shared
quantities and ``studies.tables``' helpers)."""

from __future__ import annotations

from ..tables import BASE, REASON, SHARED, table

CALIBRATION = table(
    "calibration", "One robot: the torso angle at impact that gives the cycle a target xi_c",
    BASE[0], BASE[1], """
    xi_target   | float64 | XI  | the xi_c asked for
    torso_angle | float64 | rad | torso angle at impact found (NaN when none)
    xi_c        | float64 | XI  | xi_c of the calibrated gait
    speed_target | float64 | m s^-1 | the cycle speed asked for (calibrate_speed; NaN when calibrating to xi_c)
    speed        | float64 | m s^-1 | average walking speed of the calibrated cycle: step length / step duration
    """, SHARED["case"], SHARED["delta2"], REASON,
    symbols={"torso_angle": "torso angle at impact", "xi_c": r"$\xi_c(\theta_{3f})$"})
