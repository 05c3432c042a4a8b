"""The ``basin:`` config section: the study's options model (``arcstudy schema`` documents it)."""

from __future__ import annotations

from pydantic import Field

from ..options import ENGINE_HELP, Calibrated, ControlOptions, Count, Engine, Real, control_field


class BasinOptions(Calibrated):
    """``basin:`` section (Fig 10)."""

    grid: Count = Field(40, ge=2, le=10000, description="initial pre-impact xi values iterated with the map [-]")
    max_steps: Count = Field(300, ge=1, le=100000, description="map iterations per initial xi [-]")
    check: bool = Field(True, description="re-check both sides of each edge with the full simulation")
    check_margin: Real = Field(0.02, gt=0, lt=0.5, description="relative distance from an edge of the checked points [-]")
    engine: Engine = Field("fast", description=ENGINE_HELP)
    control: ControlOptions | tuple[ControlOptions, ...] | None = control_field()
