"""The ``calibration:`` config section: the study's options model (``arcstudy schema`` documents it)."""

from __future__ import annotations

from pydantic import Field

from ...model.paper import PAPER_XI_C
from ..options import SPEED_HELP, Real, SpeedTarget, StudyOptions


class CalibrationOptions(StudyOptions):
    """``calibration:`` section (Table 2)."""

    xi_c: Real = Field(PAPER_XI_C, gt=0, description="target pre-impact xi of the cycle [(kg m^2/s)^2]")
    search: tuple[Real, Real] = Field((-0.3, 0.3), description="torso angles searched, [low, high] [rad]")
    calibrate_speed: SpeedTarget | None = Field(
        None,
        description="instead of xi_c, find the torso angle whose cycle walks at this average speed "
                    f"(step length / step duration), {SPEED_HELP}")
