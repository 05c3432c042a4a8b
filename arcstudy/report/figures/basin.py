"""The basin study's figure: Fig. 10 (the basin of attraction against R)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from ..findings import join_words, monotone_share, value_near
from ..plotting import (
    FAILED_COLOUR,
    FATE_COLOURS,
    mark_leg_length,
    no_data,
)
from ..registry import FigureSet
from ..tables import (
    LABELS,
    XI_UNIT_TEX,
    leg_length,
    ok_rows,
)
from .common import mark_failed_radii, table_named

FIGURES = FigureSet("basin")


# --------------------------------------------------------------------------------------------------
# Fig. 10

def basin_widths(basin: pd.DataFrame) -> pd.DataFrame:
    """Per radius: xi_min, xi_max, xi_c and the basin width ``xi_max - xi_min`` [(kg m^2 s^-1)^2]."""
    rows = ok_rows(basin).copy()
    rows = rows.assign(radius=rows["radius"].astype(float),
                       width=rows["xi_max"].astype(float) - rows["xi_min"].astype(float))
    return rows.sort_values("radius")


@FIGURES.paper_figure(
    "fig10", study="basin",
    title="Fig. 10 — Basin of attraction",
    shows=("Against the foot radius R: ξ_min (lower edge: below it the step is not completed and the "
           "robot rocks back), ξ_max (upper edge: the ground reaction or the impact stops being "
           "admissible) and the cycle's ξ_c, pre-impact values; the basin between the edges is "
           "shaded. Small markers: grid of starting ξ coloured by fate; large markers: full-order "
           "simulation checks at the edges (o = agrees with the prediction, x = disagrees)."),
    paper="The larger the foot radius in the stable domain, the wider the basin of attraction.",
)
def fig10_basin(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> Figure:
    """Fig. 10: xi_min, xi_max, xi_c against R, band, grid fates and simulation checks."""
    basin = basin_widths(table_named(tables, "basin"))
    fig = Figure(figsize=(8.0, 4.0), layout="constrained")
    ax = fig.subplots()
    r = basin["radius"].to_numpy(float)
    lo, hi = basin["xi_min"].to_numpy(float), basin["xi_max"].to_numpy(float)
    finite_hi = np.where(np.isfinite(hi), hi, np.nan)
    ax.fill_between(r, lo, finite_hi, color="#cfe8cf", linewidth=0, zorder=0, label="basin")
    ax.plot(r, lo, color="#1f4e79", label=r"$\xi_{min}$", zorder=3)
    ax.plot(r, finite_hi, color="#b3470c", label=r"$\xi_{max}$", zorder=3)
    if "xi_c" in basin:
        ax.plot(r, basin["xi_c"].astype(float), color="black", linestyle="--", label=r"$\xi_c$", zorder=3)
    handles = list(ax.get_legend_handles_labels()[0])
    grid = tables.get("basin_grid")
    if grid is not None and len(grid):
        for fate, colour in {**FATE_COLOURS, **{f: "0.6" for f in set(grid["fate"]) - set(FATE_COLOURS)}}.items():
            rows = grid[grid["fate"] == fate]
            if len(rows):
                ax.plot(rows["radius"], rows["xi0"], linestyle="none", marker="s", markersize=2.2,
                        color=colour, alpha=0.8, zorder=2)
                handles.append(Line2D([], [], linestyle="none", marker="s", markersize=3, color=colour,
                                      label=fate.replace("_", " ")))
    checks = tables.get("basin_checks")
    if checks is not None and len(checks):
        agrees = checks["agrees"].astype(bool)
        ax.plot(checks.loc[agrees, "radius"], checks.loc[agrees, "xi0"], linestyle="none", marker="o",
                markersize=6, markerfacecolor="none", markeredgecolor="black", markeredgewidth=1.0, zorder=5)
        ax.plot(checks.loc[~agrees, "radius"], checks.loc[~agrees, "xi0"], linestyle="none", marker="x",
                markersize=6, color=FAILED_COLOUR, markeredgewidth=1.2, zorder=5)
        handles += [Line2D([], [], linestyle="none", marker="o", markerfacecolor="none", markeredgecolor="black",
                           markersize=6, label="simulation agrees"),
                    Line2D([], [], linestyle="none", marker="x", color=FAILED_COLOUR, markersize=6,
                           label="simulation disagrees")]
    values = np.concatenate([lo, finite_hi, (grid["xi0"].to_numpy(float) if grid is not None and len(grid) else [])])
    values = values[np.isfinite(values) & (values > 0)]
    if values.size and values.max() / values.min() > 100:
        ax.set_yscale("log")
    if basin.empty:
        no_data(ax)
    mark_leg_length(ax, leg_length(manifest), label=False)
    handles += mark_failed_radii(ax, table_named(tables, "basin"))
    ax.set_xlabel(LABELS["radius"])
    ax.set_ylabel(r"pre-impact $\xi(\theta_{3f})$ " + f"[{XI_UNIT_TEX}]")
    fig.legend(handles=handles, loc="outside right upper")
    return fig


@FIGURES.caption("fig10")
def fig10_finding(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> str:
    """Basin width at R = 0, 0.5, 0.7, whether it widens over 0..0.7, what bounds it, checks."""
    basin = basin_widths(table_named(tables, "basin"))
    if basin.empty:
        return "No valid points."
    r, width = basin["radius"], basin["width"]
    parts = []
    for target in (0.0, 0.5, 0.7):
        at, w = value_near(r, width, target, tol=0.05)
        if np.isfinite(at):
            row = basin.loc[(basin["radius"] - at).abs().idxmin()]
            parts.append(f"{w:.3g} at R = {at:.2f} m (ξ from {row['xi_min']:.3g} to {row['xi_max']:.3g})")
    sentences = ["Basin width ξ_max − ξ_min: " + join_words(parts) + "." if parts else
                 "No finite basin width near R = 0, 0.5 or 0.7 m."]
    up, n = monotone_share(r, width, lo=0.0, hi=0.7, rising=True)
    if n:
        sentences.append(f"Over R = 0–0.7 m the width grows at {up} of {n} steps in R"
                         + (" (it widens with R, as the paper says)." if up == n else
                            " (not monotone)." if up else " (it narrows with R, against the paper)."))
    if "xi_max_reason" in basin:
        reasons = basin["xi_max_reason"].astype(str).value_counts()
        sentences.append("Upper edge set by: " + ", ".join(f"{k} ({v})" for k, v in reasons.items()) + ".")
    checks = tables.get("basin_checks")
    if checks is not None and len(checks):
        agree = int(checks["agrees"].astype(bool).sum())
        sentences.append(f"The full-order simulation agrees with the predicted edge at {agree} of {len(checks)} checks.")
    return " ".join(sentences)


#: A basin folder that reproduces no paper figure (a user's own sweep) gets these.
FIGURES.also_generic("fig10")
