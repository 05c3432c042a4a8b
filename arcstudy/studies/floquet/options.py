"""The ``floquet:`` config section: the study's options model (``arcstudy schema`` documents it)."""

from __future__ import annotations

from pydantic import Field

from ..options import Real, Simulated


class FloquetOptions(Simulated):
    """``floquet:`` section."""

    eps: Real = Field(1e-6, gt=0, lt=1e-2, description="relative central-difference step of the Jacobian [-]")
    rtol: Real = Field(1e-12, gt=0, lt=1e-6, description="integration tolerance (relative and absolute) [-]")
