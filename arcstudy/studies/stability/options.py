"""The ``stability:`` config section: the study's options model (``arcstudy schema`` documents it)."""

from __future__ import annotations

from pydantic import Field, model_validator

from ..options import ControlOptions, StudyOptions, control_field


class StabilityOptions(StudyOptions):
    """``stability:`` section (Figs 8-9)."""

    control: ControlOptions | tuple[ControlOptions, ...] | None = control_field()
    limits: bool = Field(
        False, description="also evaluate the limits along the cycle's stance (friction ratio, normal force, "
                           "swing-foot clearance, joint torques, speed); about 3 ms more per point, "
                           "against 0.6 ms for the map itself [-]")
    batched: bool = Field(
        False, description="evaluate the map for chunks of points at once (vectorised; ~0.05 ms a point "
                           "against ~0.5): equal to the point-by-point map to ~1e-12, not bitwise; needs "
                           "gait.friction null (no slip) and limits false [-]")

    @model_validator(mode="after")
    def _batched_without_limits(self) -> "StabilityOptions":
        if self.batched and self.control is not None and self.control.active:
            raise ValueError("batched: true computes the map only; the closed loop of a control: section needs "
                             "batched: false")
        if self.batched and self.limits:
            raise ValueError("batched: true computes the map only; the limits along the stance need "
                             "batched: false")
        return self
