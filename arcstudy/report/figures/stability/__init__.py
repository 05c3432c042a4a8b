"""The stability study's figures, one module per thing drawn: the terms of the return map's slope
against the foot radius per step angle (``slope``: Fig. 8), the stability property about the leg
length (``edge``: Fig. 9) and the generic figure of any stability sweep (``overview``)."""

from __future__ import annotations

from ...registry import FigureSet
from . import edge, overview, slope
from .overview import stability_overview, stability_overview_finding
from .edge import FIG09_STEP_ANGLE, fig09_finding, fig09_stability_property, fig09_step_angle
from .slope import fig08_finding, fig08_poincare_slope

#: The kind's figures: Figs 8 and 9, then the generic overview.
FIGURES = FigureSet.joined(slope.FIGURES, edge.FIGURES, overview.FIGURES)

__all__ = ["FIGURES", "FIG09_STEP_ANGLE", "fig08_finding", "fig08_poincare_slope", "fig09_finding",
           "fig09_stability_property", "fig09_step_angle", "stability_overview", "stability_overview_finding"]
