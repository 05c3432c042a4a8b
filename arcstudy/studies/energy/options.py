"""The ``energy:`` config section: the study's options model (``arcstudy schema`` documents it)."""

from __future__ import annotations

from pydantic import Field

from ..options import ENERGY_MEASURE_HELP, Calibrated, Count, Energetic, EnergyMeasure


class EnergyOptions(Calibrated, Energetic):
    """``energy:`` section (Fig 12)."""

    points: Count = Field(4001, ge=101, le=100001, description="th3 samples for the work integrals [-]")
    measure: EnergyMeasure = Field("total_power", description="the measure of cost_of_transport (Fig 12 plots "
                                                              "the paper's, total_power): " + ENERGY_MEASURE_HELP)
