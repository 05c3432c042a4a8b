"""The ``step_height:`` config section: the study's options model (``arcstudy schema`` documents it)."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from ..options import Count, Real, Rough


class StepHeightOptions(Rough):
    """``step_height:`` section: the largest single step down and up that the cycle survives."""

    survive_steps: Count = Field(30, ge=0, le=10000, description="level steps after the step that must complete [-]")
    tolerance: Real = Field(2e-4, gt=0, lt=0.1, description="bisection tolerance of each limit [m]")
    scuff_allowance: Real = Field(
        1e-3, gt=0, lt=0.05,
        description="the second pair of limits (step_down_max_allowed, step_up_max_allowed) is found with "
                    "this scuff_tolerance: a graze up to this deep is not a fall [m]")
    edge_sensitivity: tuple[Literal["swing_crossing", "trailing_contact"] | Annotated[Real, Field(gt=-0.5, lt=1.0)], ...] = Field(
        (), max_length=20,
        description="edges whose step-down limit is found too, one row each in the table step_height_edges: "
                    "swing_crossing, trailing_contact, or a distance beyond the cycle's own trailing contact (its "
                    "stance foot's contact at the impact on level ground), e.g. 0.01 for an edge 1 cm further "
                    "ahead; needs engine: fast and no control: [m]")

    @model_validator(mode="after")
    def _edges_need_the_compiled_loop(self) -> "StepHeightOptions":
        if any(e != "swing_crossing" for e in self.edge_sensitivity) and (self.engine != "fast" or self.control is not None):
            raise ValueError("edge_sensitivity: edges other than swing_crossing need engine: fast and no control: section")
        return self
