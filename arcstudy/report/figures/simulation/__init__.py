"""The simulation study's figures, one module per thing drawn: one step of the full model
(``step``: Fig. 3's stick diagrams, Fig. 4's time responses) and its convergence to the cycle from
a perturbed start (``convergence``: Fig. 11, also any simulation sweep's generic figure)."""

from __future__ import annotations

from ...registry import FigureSet
from . import convergence, step
from .convergence import FIG11_RADII, fig11_convergence, fig11_expected, fig11_finding
from .step import FIG03_RADII, FIG04_RADIUS, fig03_finding, fig03_stick_diagrams, fig04_finding, fig04_time_responses

#: The kind's figures: Figs 3 and 4, then Fig. 11.
FIGURES = FigureSet.joined(step.FIGURES, convergence.FIGURES)

__all__ = ["FIGURES", "FIG03_RADII", "FIG04_RADIUS", "FIG11_RADII", "fig03_finding", "fig03_stick_diagrams",
           "fig04_finding", "fig04_time_responses", "fig11_convergence", "fig11_expected", "fig11_finding"]
