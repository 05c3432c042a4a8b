"""The step-height study's table, declared once (imports nothing of the physics)."""

from __future__ import annotations

from ...declare import Column, Table
from ..quantities import quantity

#: The rough-ground studies' point columns (terrain's tables start with them too).
POINT = (quantity("radius"), quantity("step_angle", "angle between the legs at impact"),
         quantity("torso_angle", "absolute torso angle at impact (calibrated)"),
         quantity("leg_length", "leg length at impact"))
REASON = quantity("reason", "why the status is not ok, in words")

STEP_HEIGHT = Table("step_height", "Largest single step down and up that the cycle survives, per point", (
    *POINT,
    quantity("step_down_max"),
    quantity("step_down_failure"),
    Column("step_up_max", "float64", "m", "largest single step up followed by survive_steps level steps"),
    Column("step_up_failure", "string", "-", "the fall just beyond the step-up limit, ok if max_height survives"),
    Column("step_down_scuff_depth", "float64", "m", "deepest graze of the swing foot in the fall just beyond "
                                                     "the step-down limit, when it is a scuff (NaN otherwise)"),
    Column("step_down_scuff_duration", "float64", "s", "how long that graze lasted (NaN when the fall is not a scuff)"),
    Column("scuff_allowance", "float64", "m", "the scuff_tolerance of the *_allowed limits"),
    Column("step_down_max_allowed", "float64", "m", "largest single step down, a graze up to scuff_allowance deep allowed"),
    Column("step_down_failure_allowed", "string", "-", "the fall just beyond step_down_max_allowed"),
    Column("step_up_max_allowed", "float64", "m", "largest single step up, a graze up to scuff_allowance deep allowed"),
    Column("step_up_failure_allowed", "string", "-", "the fall just beyond step_up_max_allowed"),
    quantity("xi_c", "pre-impact xi of the cycle"),
    quantity("delta2", "slope of the analytic Poincaré map"),
    quantity("xi_min", "lower basin edge (pre-impact)"),
    quantity("engine", "simulator engine"),
    REASON,
))

STEP_HEIGHT_EDGES = Table("step_height_edges", "The step-down limit per place of the step's edge "
                                               "(step_height.edge_sensitivity), per point", (
    *POINT,
    Column("step_edge", "string", "-", "where the lower level begins (the edge option): swing_crossing, "
                                       "trailing_contact, or the edge's distance beyond the cycle's trailing contact"),
    Column("edge_offset", "float64", "m", "the edge's distance beyond the cycle's trailing contact (NaN for the "
                                          "named edges)"),
    Column("edge_distance", "float64", "m", "the edge's distance ahead of the stance foot's foothold (NaN for the "
                                            "named edges)"),
    Column("cycle_roll", "float64", "m", "how far the stance foot's contact rolls in the cycle's step, R (th3_i - th3_f)"),
    quantity("step_down_max", "largest single step down followed by survive_steps level steps, with "
                                            "this edge: the drops scanned up in 1 mm steps to the first that falls, "
                                            "then bisected (the study's own edge: step_down_max)"),
    quantity("step_down_failure", "the fall just beyond that limit, ok if max_height survives"),
    REASON,
))
