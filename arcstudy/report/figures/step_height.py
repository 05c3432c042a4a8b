"""The step-height study's figure: how high a single step up or down each foot radius survives
(``configs/beyond-paper/rough-ground-step-height.yaml`` makes the report's section)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from ..plotting import line_colours, mark_leg_length, no_data
from ..registry import FigureSet
from ..tables import leg_length, ok_rows
from .terrain import FALL_COLOURS, FALL_MARKERS, radius_label  # noqa: F401

FIGURES = FigureSet("step_height")


# --- step height ----------------------------------------------------------------------------------

@FIGURES.generic_figure(
    "step_height",
    title="Walking on rough ground — the largest single step the gait survives",
    shows=("(a) The largest step down and step up (one step onto a new level, then 30 level steps without "
           "a fall, starting on the cycle) against the foot radius R; the marker names the fall just "
           "beyond each limit. Solid: any graze of the swing foot is a fall (scuff); dashed: a graze up "
           "to the scuff allowance is not. (b), with step_height.edge_sensitivity: the step-down limit "
           "for each place of the step's edge (log axis): at the swing foot's crossing of the stance leg "
           "(th3 = 0, the idealisation of (a)), at the trailing foot's contact, or further ahead."),
)
def step_height_limits(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> Figure:
    table = ok_rows(tables.get("step_height", pd.DataFrame())).sort_values("radius") \
        if "step_height" in tables else pd.DataFrame()
    edges = tables.get("step_height_edges")
    edges = ok_rows(edges) if edges is not None and not edges.empty else pd.DataFrame()
    fig = Figure(figsize=(6.4 if edges.empty else 10.5, 3.3), layout="constrained")
    ax = fig.subplots() if edges.empty else fig.subplots(1, 2, width_ratios=(1.0, 1.0))[0]
    if not edges.empty:
        _edge_panel(fig.axes[1], edges)
    ax.set_xlabel(r"foot radius $R$ [m]")
    ax.set_ylabel("largest single step [cm]")
    if table.empty:
        no_data(ax)
        return fig
    for key, fail_key, colour, label in (("step_down_max", "step_down_failure", "#2166ac", "step down |h|"),
                                         ("step_up_max", "step_up_failure", "#b2182b", "step up h")):
        ax.plot(table["radius"], 100 * table[key], color=colour, label=label, zorder=2)
        for failure, rows in table.groupby(fail_key):
            ax.plot(rows["radius"], 100 * rows[key], linestyle="none", color=colour,
                    marker=FALL_MARKERS.get(failure, "o"), markersize=6, zorder=3)
        allowed = f"{key}_allowed"
        if allowed in table and not np.allclose(table[allowed], table[key], rtol=0, atol=1e-9):
            mm = 1000 * float(table["scuff_allowance"].iloc[0])
            ax.plot(table["radius"], 100 * table[allowed], color=colour, linestyle="--", zorder=2,
                    label=f"{label}, grazes <= {mm:.3g} mm allowed")
            for failure, rows in table.groupby(f"{fail_key}_allowed"):
                ax.plot(rows["radius"], 100 * rows[allowed], linestyle="none", color=colour, markerfacecolor="none",
                        marker=FALL_MARKERS.get(failure, "o"), markersize=6, zorder=3)
    mark_leg_length(ax, leg_length(manifest))
    ax.set_ylim(bottom=0)
    failures = sorted(set(table["step_down_failure"]) | set(table["step_up_failure"])
                      | set(table.get("step_down_failure_allowed", ())) | set(table.get("step_up_failure_allowed", ()))
                      | set(edges.get("step_down_failure", ())))
    handles = ax.get_legend_handles_labels()[0] + [
        Line2D([], [], linestyle="none", marker=FALL_MARKERS.get(f, "o"), color="0.3", label=f"fails by {f}"
               if f != "ok" else "max_height survived") for f in failures]
    fig.legend(handles=handles, loc="outside right upper")
    if not edges.empty:
        ax.set_title("(a) edge at th3 = 0", loc="left")
    return fig


def _edge_order(edges: pd.DataFrame) -> list[str]:
    """The edge choices in the order of the table's rows (named ones first, then by distance)."""
    named = [e for e in ("swing_crossing", "trailing_contact") if e in set(edges["step_edge"])]
    distances = edges[~edges["step_edge"].isin(named)].sort_values("edge_offset")["step_edge"].drop_duplicates().tolist()
    return named + distances


def _edge_panel(ax, edges: pd.DataFrame) -> None:
    """Panel (b): the step-down limit against R for each edge choice, markers naming the fall beyond."""
    ax.set_xlabel(r"foot radius $R$ [m]")
    ax.set_ylabel("largest single step down [cm]")
    ax.set_yscale("log")
    order = _edge_order(edges)
    colours = line_colours(len(order))
    for colour, edge in zip(colours, order):
        rows = edges[edges["step_edge"] == edge].sort_values("radius")
        label = {"swing_crossing": "at th3 = 0 (swing crossing)", "trailing_contact": "at the trailing foot's contact"}.get(
            edge, f"{1000 * float(rows['edge_offset'].iloc[0]):+.3g} mm beyond the cycle's trailing contact")
        limit = 100 * rows["step_down_max"].clip(lower=1e-5)
        ax.plot(rows["radius"], limit, color=colour, label=label, zorder=2)
        for failure, sub_rows in rows.groupby("step_down_failure"):
            ax.plot(sub_rows["radius"], 100 * sub_rows["step_down_max"].clip(lower=1e-5), linestyle="none",
                    color=colour, marker=FALL_MARKERS.get(failure, "o"), markersize=6, zorder=3)
    ax.set_title("(b) step down, by where the edge is", loc="left")
    ax.legend(fontsize=7, loc="center left", title="edge of the upper tread", title_fontsize=7)


def edge_sentences(edges: pd.DataFrame) -> list[str]:
    """What the edge sensitivity says (``step_height_edges``), for the step-height caption."""
    if edges is None or edges.empty:
        return []
    edges = ok_rows(edges)
    sentences = ["Where the lower level begins is an idealisation: the limits of the solid lines put it where "
                 "the swing foot passes the stance leg (th3 = 0), although for R > 0 the stance foot rolls on "
                 "the upper tread past that point until the impact (by "
                 + ", ".join(f"{100 * r:.1f}" for r in sorted(edges["cycle_roll"].unique()) if r > 0)
                 + " cm in the cycle's step): they are upper bounds for that edge."]
    for edge in _edge_order(edges):
        if edge == "swing_crossing":
            continue
        rows = edges[edges["step_edge"] == edge].sort_values("radius")
        what = ("With the edge at the trailing foot's contact (the upper tread ends where the stance foot is at "
                "the impact)" if edge == "trailing_contact" else
                f"With the edge {1000 * float(rows['edge_offset'].iloc[0]):.3g} mm beyond the cycle's trailing contact")
        sentences.append(what + " the step-down limit is "
                         + ", ".join(f"{100 * h:.2f} cm at R = {r:.2g} m ({f})" for r, h, f in
                                     zip(rows["radius"], rows["step_down_max"], rows["step_down_failure"])) + ".")
    return sentences


@FIGURES.caption("step_height", generic=True)
def step_height_finding(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> str:
    table = ok_rows(tables.get("step_height", pd.DataFrame()))
    if table.empty:
        return "No valid points."
    table = table.sort_values("radius")
    first, last = table.iloc[0], table.iloc[-1]
    sentences = [f"The largest single step down grows from {100 * first['step_down_max']:.2f} cm at "
                 f"R = {first['radius']:.2g} m ({first['step_down_failure']} beyond it) to "
                 f"{100 * last['step_down_max']:.2f} cm at R = {last['radius']:.2g} m ({last['step_down_failure']})."]
    up = table["step_up_max"]
    if up.max() - up.min() <= 2e-3 * max(up.max(), 1e-9) + 4e-4:
        sentences.append(f"The largest step up is {100 * up.mean():.2f} cm at every radius, beyond it the robot "
                         f"{' / '.join(sorted(set(table['step_up_failure'])))}s: that is the swing foot's clearance at "
                         "mid-step, set by the path design, not by the foot.")
    else:
        best = table.loc[up.idxmax()]
        sentences.append(f"The largest step up ranges over {100 * up.min():.2f}-{100 * up.max():.2f} cm, "
                         f"largest at R = {best['radius']:.2g} m.")
    tighter = table[table["step_down_max"] < table["step_up_max"]]["radius"]
    if len(tighter):
        sentences.append(f"Stepping down is the tighter limit for R <= {tighter.max():.2g} m.")
    if "step_down_max_allowed" in table:
        moved = table[table["step_down_max_allowed"] > table["step_down_max"] + 1e-9]
        mm = 1000 * float(table["scuff_allowance"].iloc[0])
        if len(moved):
            sentences.append(
                f"A graze of the swing foot sets the step-down limit at R = {', '.join(f'{r:.2g}' for r in moved['radius'])} m: "
                f"allowing grazes up to {mm:.3g} mm deep moves it to "
                + ", ".join(f"{100 * v:.2f} cm" for v in moved["step_down_max_allowed"])
                + f" ({' / '.join(sorted(set(moved['step_down_failure_allowed'])))} beyond).")
        else:
            sentences.append(f"No step-down limit is set by a graze: allowing grazes up to {mm:.3g} mm deep moves none.")
    sentences += edge_sentences(tables.get("step_height_edges"))
    return " ".join(sentences)
