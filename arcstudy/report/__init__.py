"""The report: figure functions (one per paper figure, matplotlib ``Figure`` objects, no pyplot
state) and one self-contained HTML page over result directories.

>>> from arcstudy.report import build_report
>>> build_report(["out/report/fig08-stability"], "out/report.html")  # doctest: +SKIP
"""

from .build import ReportError, build_report, figure_to_svg, read_manifest, read_tables
from .figures import FIGURE_SETS, figures_for, registered
from .manifest import reproduces_of
from .registry import FigureSet, FigureSpec, paper_key

__all__ = [
    "FIGURE_SETS",
    "FigureSet",
    "FigureSpec",
    "ReportError",
    "build_report",
    "figure_to_svg",
    "figures_for",
    "paper_key",
    "read_manifest",
    "read_tables",
    "registered",
    "reproduces_of",
]
