"""The ``step_height:`` config section: the study's options model (``arcstudy schema`` documents it)."""

from __future__ import annotations

from pydantic import Field

from ..options import Count, Real, Rough


class StepHeightOptions(Rough):
    """``step_height:`` section: the largest single step down and up that the cycle survives."""

    survive_steps: Count = Field(30, ge=0, le=10000, description="level steps after the step that must complete [-]")
    tolerance: Real = Field(2e-4, gt=0, lt=0.1, description="bisection tolerance of each limit [m]")
    scuff_allowance: Real = Field(
        1e-3, gt=0, lt=0.05,
        description="the second pair of limits (step_down_max_allowed, step_up_max_allowed) is found with "
                    "this scuff_tolerance: a graze up to this deep is not a fall [m]")
