"""The ``com:`` config section: the study's options model (``arcstudy schema`` documents it)."""

from __future__ import annotations

from pydantic import Field

from ...model.paper import PAPER_XI_C
from ..options import Calibrated, Count, Real


class ComOptions(Calibrated):
    """``com:`` section (Figs 5-6)."""

    points: Count = Field(61, ge=3, le=5001, description="th3 samples of the CoM path [-]")
    xi: Real | None = Field(PAPER_XI_C, gt=0, description="pre-impact xi at which the impact velocities are taken; "
                                                          "null = the cycle's xi_c (what a robot file sets) [(kg m^2/s)^2]")
