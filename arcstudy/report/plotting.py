"""Shared look of the report's figures and small drawing helpers (no pyplot, no global state).

``FIGURE_STYLE`` is applied with ``matplotlib.rc_context`` while a figure is built and rendered, so
the rest of the process keeps its own rcParams.
"""

from __future__ import annotations

import contextlib

import matplotlib
import numpy as np
from matplotlib.axes import Axes
from matplotlib.colors import to_rgba
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from .findings import CASE_ORDER, CASE_WORDS

FIGURE_STYLE = {
    "font.size": 8.5,
    "axes.titlesize": 9,
    "axes.labelsize": 8.5,
    "xtick.labelsize": 8,
    "ytick.labelsize": 8,
    "legend.fontsize": 8,
    "legend.frameon": False,
    "axes.grid": True,
    "grid.alpha": 0.35,
    "grid.linewidth": 0.5,
    "axes.linewidth": 0.7,
    "lines.linewidth": 1.4,
    "lines.markersize": 3.5,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "axes.formatter.useoffset": False,
    "figure.dpi": 100,
    "savefig.dpi": 150,
    # Text as paths: the SVG needs no font; a fixed salt keeps element ids reproducible.
    "svg.fonttype": "path",
    "svg.hashsalt": "arcstudy",
}

#: Background colours of the stability cases (colour-blind safe, light enough to read lines on).
CASE_COLOURS = {
    "stable": "#cfe8cf",
    "neutral": "#d9d9d9",
    "unstable": "#f6cdc4",
    "no_cycle": "#fbe6a8",
}
#: Marker of a point by case (filled for a stable cycle, open where there is no stable cycle).
CASE_MARKERS = {"stable": "o", "neutral": "D", "unstable": "o", "no_cycle": "x"}
LEG_COLOUR = "0.25"
FAILED_COLOUR = "#b2182b"


@contextlib.contextmanager
def figure_style():
    """Context in which figures are built and saved."""
    with matplotlib.rc_context(FIGURE_STYLE):
        yield


def line_colours(n: int, cmap: str = "viridis") -> list:
    """``n`` colours from a sequential map (for an ordered parameter such as the step angle)."""
    colours = matplotlib.colormaps[cmap](np.linspace(0.0, 0.85, max(n, 1)))
    return [tuple(c) for c in colours]


def mark_leg_length(ax: Axes, leg_length: float, *, label: bool = True) -> None:
    """Dashed vertical line at the leg length at impact l [m] (the predicted stability edge)."""
    ax.axvline(leg_length, color=LEG_COLOUR, linestyle="--", linewidth=0.9, zorder=1,
               label=f"$l$ = {leg_length:.2f} m (leg length at impact)" if label else None)


def reference_line(ax: Axes, level: float) -> None:
    """Thin solid horizontal line at ``level`` (1 for the delta panels, 0 for V)."""
    ax.axhline(level, color="black", linewidth=0.7, zorder=1)


def mark_cases(ax: Axes, x, y, cases, colour) -> None:
    """Overlay markers on a curve by case: filled = stable, open = unstable, x = no cycle."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    cases = np.asarray(cases, dtype=object)
    for case, marker in CASE_MARKERS.items():
        keep = cases == case
        if not keep.any():
            continue
        face = colour if case in ("stable", "neutral") else "white"
        if marker == "x":
            ax.plot(x[keep], y[keep], linestyle="none", marker="x", color=colour, zorder=3)
        else:
            ax.plot(x[keep], y[keep], linestyle="none", marker=marker, markerfacecolor=face,
                    markeredgecolor=colour, markeredgewidth=0.8, zorder=3)


def case_marker_handles(cases_present) -> list[Line2D]:
    """Legend handles for the case markers present in the data."""
    handles = []
    for case in CASE_ORDER:
        if case not in cases_present:
            continue
        marker = CASE_MARKERS[case]
        face = "0.3" if case in ("stable", "neutral") else "white"
        handles.append(Line2D([], [], linestyle="none", marker=marker, color="0.3",
                              markerfacecolor=face if marker != "x" else "0.3",
                              markeredgewidth=0.8, label=CASE_WORDS[case]))
    return handles


def shade_cases(ax: Axes, x, cases) -> list[Patch]:
    """Shade the x-range of each case: each point owns the half-way span to its neighbours.

    Returns the legend handles of the cases drawn, in the order stable, neutral, unstable, no cycle.
    """
    x = np.asarray(x, dtype=float)
    cases = np.asarray(cases, dtype=object)
    order = np.argsort(x, kind="stable")
    x, cases = x[order], cases[order]
    if len(x) == 0:
        return []
    edges = np.concatenate([[x[0]], 0.5 * (x[1:] + x[:-1]), [x[-1]]])
    drawn = set()
    for i, case in enumerate(cases):
        if case == "failed":
            ax.axvspan(edges[i], edges[i + 1], facecolor="white", edgecolor="0.6", hatch="////",
                       linewidth=0, zorder=0)
        elif case in CASE_COLOURS:
            ax.axvspan(edges[i], edges[i + 1], color=CASE_COLOURS[case], linewidth=0, zorder=0)
        else:
            continue
        drawn.add(case)
    handles = [Patch(facecolor=to_rgba(CASE_COLOURS[c]), edgecolor="none", label=CASE_WORDS[c])
               for c in CASE_ORDER if c in drawn]
    if "failed" in drawn:
        handles.append(Patch(facecolor="white", edgecolor="0.6", hatch="////", linewidth=0,
                             label="failed point"))
    return handles


def mark_failed(ax: Axes, x, colour=FAILED_COLOUR) -> None:
    """Small crosses along the bottom of a panel at the abscissae of failed (unplotted) points."""
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    if x.size:
        ax.plot(x, np.full(x.shape, 0.03), transform=ax.get_xaxis_transform(), linestyle="none",
                marker="X", markersize=5, color=colour, markeredgecolor="white",
                markeredgewidth=0.4, clip_on=False, zorder=4)


def failed_handle() -> Line2D:
    """Legend handle matching :func:`mark_failed`."""
    return Line2D([], [], linestyle="none", marker="X", markersize=5, color="0.35",
                  markeredgecolor="white", markeredgewidth=0.4, label="failed (not plotted)")


def legend_header(text: str) -> Line2D:
    """An invisible legend entry that reads as a heading for the entries after it."""
    return Line2D([], [], linestyle="none", marker="none", label=text)


def symmetric_limits(ax: Axes, values, *, margin: float = 1.1, floor: float = 1e-12) -> None:
    """y-limits symmetric about 0 (so twin axes share their zero line)."""
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    span = float(np.max(np.abs(values))) if values.size else 1.0
    span = max(span, floor) * margin
    ax.set_ylim(-span, span)


def no_data(ax: Axes, message: str = "no valid points") -> None:
    """Write a message in an empty panel instead of leaving it blank."""
    ax.text(0.5, 0.5, message, transform=ax.transAxes, ha="center", va="center", color="0.4")
