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


# --------------------------------------------------------------------------------------------------
# colour by foot radius, arrows, stick figures

#: Colour map of the foot radius R wherever lines or points are coloured by it (Figs 5-7, 11).
RADIUS_CMAP = "viridis"
#: Stick diagram colours: stance leg dark, swing leg light, torso, contact point.
STANCE_COLOUR = "#1b3a5c"
SWING_COLOUR = "#7fa7d1"
TORSO_COLOUR = "0.15"
CONTACT_COLOUR = "#c23b22"
#: Colours of the basin-grid fates (Fig. 10).
FATE_COLOURS = {
    "converges": "#1a9850",
    "rocks_back": "#f28e2b",
    "lifts_off": "#8e44ad",
    "diverges": "#d62728",
    "leaves_basin": "0.45",
}


def radius_norm(radii):
    """A colour normalisation over the radii shown [m] (a single radius gets a unit-wide range)."""
    from matplotlib.colors import Normalize

    radii = np.asarray(radii, dtype=float)
    radii = radii[np.isfinite(radii)]
    lo, hi = (float(radii.min()), float(radii.max())) if radii.size else (0.0, 1.0)
    if hi <= lo:
        lo, hi = lo - 0.5, hi + 0.5
    return Normalize(vmin=lo, vmax=hi)


def radius_colour(norm, radius: float):
    """The colour of foot radius ``radius`` [m] under ``norm`` (the upper 15 % of the map is unused,
    as in :func:`line_colours`, so the lightest line stays readable)."""
    return matplotlib.colormaps[RADIUS_CMAP](0.85 * float(np.clip(norm(radius), 0.0, 1.0)))


def radius_colorbar(fig, axes, norm, label: str = r"foot radius $R$ [m]"):
    """One colorbar of the foot radius for ``axes`` (a list shares it)."""
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import ListedColormap

    base = matplotlib.colormaps[RADIUS_CMAP]
    cmap = ListedColormap(base(np.linspace(0.0, 0.85, 256)))
    bar = fig.colorbar(ScalarMappable(norm=norm, cmap=cmap), ax=axes, pad=0.01, fraction=0.04, aspect=30)
    bar.set_label(label)
    bar.outline.set_linewidth(0.5)
    return bar


def arrow(ax: Axes, start, delta, colour, *, width: float = 1.1, head: float = 6.0) -> None:
    """An arrow from ``start`` along ``delta`` in data coordinates (so it stays tangent to a path
    drawn in the same axes, whatever the aspect ratio)."""
    x, y = float(start[0]), float(start[1])
    # annotations do not count for autoscaling: add both ends to the data limits
    ax.update_datalim([(x, y), (x + float(delta[0]), y + float(delta[1]))])
    ax.autoscale_view()
    ax.annotate("", xy=(x + float(delta[0]), y + float(delta[1])), xytext=(x, y),
                arrowprops={"arrowstyle": f"-|>,head_length={head / 10:.2f},head_width={head / 20:.2f}",
                            "color": colour, "linewidth": width, "shrinkA": 0, "shrinkB": 0},
                annotation_clip=False, zorder=4)


def draw_stick_figure(ax: Axes, segments: dict, *, alpha: float = 1.0, linewidth: float = 1.1) -> None:
    """Draw one configuration from :func:`arcstudy.model.drawing.stick_segments`.

    Stance leg dark, swing leg light; thigh drawn thicker than the shank; feet as arcs; the stance
    contact point as a small dot.
    """
    for leg, colour, z in zip(segments["legs"], (STANCE_COLOUR, SWING_COLOUR), (3, 2)):
        ax.plot(*leg["thigh"].T, color=colour, linewidth=linewidth * 1.6, alpha=alpha, zorder=z,
                solid_capstyle="round")
        ax.plot(*leg["shank"].T, color=colour, linewidth=linewidth, alpha=alpha, zorder=z)
        ax.plot(*leg["foot_arc"].T, color=colour, linewidth=linewidth * 1.2, alpha=alpha, zorder=z)
    ax.plot(*segments["torso"].T, color=TORSO_COLOUR, linewidth=linewidth * 1.8, alpha=alpha, zorder=4,
            solid_capstyle="round")
    ax.plot(*segments["hip"], marker="o", markersize=2.2, color=TORSO_COLOUR, alpha=alpha, zorder=5)
    ax.plot(*segments["contact"], marker="o", markersize=2.6, color=CONTACT_COLOUR, alpha=alpha,
            linestyle="none", zorder=5)


def stick_legend_handles() -> list[Line2D]:
    """Legend entries of :func:`draw_stick_figure`."""
    return [
        Line2D([], [], color=STANCE_COLOUR, linewidth=1.8, label="stance leg"),
        Line2D([], [], color=SWING_COLOUR, linewidth=1.8, label="swing leg"),
        Line2D([], [], color=TORSO_COLOUR, linewidth=2.0, label="torso (drawn 0.6 m)"),
        Line2D([], [], color=CONTACT_COLOUR, marker="o", markersize=3, linestyle="none",
               label="stance contact point"),
        Line2D([], [], color="0.5", linewidth=0.8, label="ground"),
    ]


def ensure_span(ax: Axes, values, span: float) -> None:
    """Widen the y-limits to at least ``span`` around the data's middle (no-op if already wider)."""
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    if not values.size:
        return
    lo, hi = float(values.min()), float(values.max())
    if hi - lo < span:
        middle = 0.5 * (lo + hi)
        ax.set_ylim(middle - 0.55 * span, middle + 0.55 * span)
