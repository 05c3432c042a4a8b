"""The report's figure modules (being split into one module per study kind)."""

from . import feedback, floquet, optimize, passive, soft_contact, terrain  # noqa: F401  (register their figures)
from .paper import *  # noqa: F401,F403
from .paper import FIG11_RADII, PAPER_TABLE2, basin_widths, calibration_comparison, table01_parameters  # noqa: F401
