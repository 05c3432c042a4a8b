"""Fig. 9: the property of stability with respect to the foot radius, V and δ² − 1 against R at
one step angle, the case (stable, neutral, unstable, no cycle) shaded behind."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from ...findings import (
    CASE_WORDS,
    case_intervals,
    crossings,
    describe_interval,
    join_words,
    value_span,
)
from ...plotting import (
    mark_leg_length,
    no_data,
    reference_line,
    shade_cases,
    symmetric_limits,
)
from ...manifest import gait_of
from ...registry import FigureSet
from ...tables import (
    LABELS,
    axis_label,
    column,
    find_column,
    leg_length,
    ok_rows,
    sorted_valid,
)
from ..common import (
    crossing_text,
    radius_limits,
    stability_table,
)

FIGURES = FigureSet("stability")

#: The step angle Fig. 9 shows when the sweep has several [rad].
FIG09_STEP_ANGLE = 0.24


# --------------------------------------------------------------------------------------------------
# Fig. 9

def fig09_step_angle(table: pd.DataFrame) -> float | None:
    """The step angle Fig. 9 shows: the only one swept, else 0.24 rad if present, else the median."""
    step = find_column(table, "step_angle")
    if step is None:
        return None
    values = np.unique(table[step].astype(float).round(9).dropna())
    if len(values) == 1:
        return float(values[0])
    near = values[np.isclose(values, FIG09_STEP_ANGLE)]
    if near.size:
        return float(near[0])
    return float(values[len(values) // 2])


def _fig09_rows(table: pd.DataFrame, manifest: Mapping) -> tuple[pd.DataFrame, float | None]:
    """The rows of the step angle shown, and that step angle [rad] (from the config if not swept)."""
    step = find_column(table, "step_angle")
    value = fig09_step_angle(table)
    if step is None or value is None:
        return table, gait_of(manifest).step_angle
    return table[np.isclose(table[step].astype(float), value)], value


@FIGURES.paper_figure(
    "fig09", study="stability",
    title="Fig. 9 — The property of stability with respect to the foot radii",
    shows=("V(θ3f) (left axis) and δ² − 1 (right axis, both axes symmetric about 0 so they share "
           "the zero line) against the foot radius R for one step angle; the background shows the "
           "case at each radius (stable, neutral, unstable, no cycle); dashed: leg length at impact."),
    paper=("V and δ² − 1 have opposite signs, so a cyclic motion exists for every R: stable for "
           "R < 0.8 m, neutral at R = 0.8 m (every ξ is cyclic), unstable for R > 0.8 m."),
)
def fig09_stability_property(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> Figure:
    """Fig. 9: V and delta2 - 1 against R on twin axes, background shaded by case."""
    table = stability_table(tables)
    rows, value = _fig09_rows(table, manifest)
    radius = find_column(table, "radius")
    case = find_column(table, "case")
    valid = ok_rows(rows).sort_values(radius)
    l_impact = leg_length(manifest)

    fig = Figure(figsize=(7.0, 3.8), layout="constrained")
    ax_v = fig.subplots()
    ax_d = ax_v.twinx()
    ax_d.spines["right"].set_visible(True)
    ax_d.grid(False)
    v_colour, d_colour = "#1f4e79", "#b3470c"
    handles = []
    if case is not None and not rows.empty:
        cases = rows[case].where(rows.index.isin(valid.index), "failed")
        handles += shade_cases(ax_v, rows[radius], cases)
    if valid.empty:
        no_data(ax_v)
    else:
        r, v = sorted_valid(valid[radius], column(valid, "V"))
        r_d, d = sorted_valid(valid[radius], column(valid, "delta2"))
        (line_v,) = ax_v.plot(r, v, color=v_colour, marker="o", markersize=3, label=r"$V(\theta_{3f})$")
        (line_d,) = ax_d.plot(r_d, d - 1.0, color=d_colour, linestyle="--", marker="s",
                              markersize=3, label=r"$\delta^2-1$")
        symmetric_limits(ax_v, v)
        symmetric_limits(ax_d, d - 1.0)
        handles = [line_v, line_d] + handles
    reference_line(ax_v, 0.0)
    mark_leg_length(ax_v, l_impact)
    handles.append(ax_v.get_lines()[-1])
    ax_v.set_xlim(radius_limits(table[radius]))
    ax_v.set_xlabel(axis_label(radius))
    ax_v.set_ylabel(LABELS["V"], color=v_colour)
    ax_d.set_ylabel(LABELS["delta2_minus_1"], color=d_colour)
    ax_v.tick_params(axis="y", colors=v_colour)
    ax_d.tick_params(axis="y", colors=d_colour)
    if value is not None:
        ax_v.set_title(f"step angle $h_1(\\theta_{{3f}})$ = {value:.2f} rad", loc="left")
    fig.legend(handles=handles, loc="outside lower center", ncol=min(len(handles), 7),
               handlelength=1.6, columnspacing=1.2)
    return fig


@FIGURES.caption("fig09")
def fig09_finding(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> str:
    """Edge radius, sign agreement of V and delta2 - 1, and the R-intervals of each case."""
    table = stability_table(tables)
    rows, value = _fig09_rows(table, manifest)
    radius = find_column(table, "radius")
    valid = ok_rows(rows)
    head = f"For step angle {value:.2f} rad: " if value is not None else ""
    if valid.empty:
        return head + "no valid points."
    r = valid[radius].astype(float)
    v = column(valid, "V").astype(float)
    d = column(valid, "delta2").astype(float) - 1.0
    sentences = []
    edge = crossings(r, d, level=0.0)
    if edge:
        sentences.append(f"δ² − 1 changes sign at R = {crossing_text(edge)} "
                         f"(leg length at impact l = {leg_length(manifest):.2f} m).")
    else:
        sentences.append(f"δ² − 1 keeps one sign over R = {value_span(r.min(), r.max(), '.2f', 'm')} "
                         f"({value_span(d.min(), d.max())}).")
    both = np.isfinite(v) & np.isfinite(d) & (v != 0) & (d != 0)
    opposite = int((np.sign(v[both]) != np.sign(d[both])).sum())
    sentences.append(f"V and δ² − 1 have opposite signs at {opposite} of {int(both.sum())} valid "
                     "points where both are non-zero.")
    if (case := find_column(table, "case")) is not None:
        runs = [f"{CASE_WORDS.get(c, c)} for {describe_interval('R', lo, hi, 'm')}"
                for c, lo, hi in case_intervals(r, valid[case])]
        if runs:
            sentences.append("The tool finds the cycle " + join_words(runs) + ".")
    return head + " ".join(sentences)
