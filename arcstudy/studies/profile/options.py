"""The ``profile:`` config section: the study's options model (``arcstudy schema`` documents it)."""

from __future__ import annotations

from pydantic import Field

from ..options import Calibrated, Count


class ProfileOptions(Calibrated):
    """``profile:`` section (Fig 7)."""

    points: Count = Field(61, ge=3, le=5001, description="th3 samples over the step [-]")
