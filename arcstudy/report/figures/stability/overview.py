"""The generic figure of any stability sweep: δ² and V against the foot radius (or the coordinate
with the most values), one line per combination of the other swept coordinates."""

from __future__ import annotations

from collections.abc import Mapping

import pandas as pd
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from ...findings import (
    case_counts,
    crossings,
    describe_counts,
    join_words,
    value_span,
)
from ...plotting import (
    case_marker_handles,
    failed_handle,
    legend_header,
    mark_cases,
    mark_failed,
    mark_leg_length,
    no_data,
    reference_line,
)
from ...registry import FigureSet
from ...tables import (
    LABELS,
    SYMBOLS,
    axis_label,
    find_column,
    leg_length,
    ok_rows,
    unit_of,
)
from ..common import (
    coordinate_name,
    line_styles,
    crossing_text,
    generic_axes,
    line_groups,
    MAX_LINES,
    stability_table,
)

FIGURES = FigureSet("stability")


@FIGURES.generic_figure(
    "stability",
    title="Stability of the cyclic motion",
    shows=("δ² (the slope of the Poincaré return map; the cycle is stable where δ² < 1 and V > 0) "
           "and V(θ3f) against the foot radius (or the sweep coordinate with the most values), one "
           "line per combination of the other swept coordinates."),
)
def stability_overview(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> Figure:
    """delta2 and V against one sweep coordinate, one line per combination of the others."""
    table = stability_table(tables)
    valid = ok_rows(table)
    x, others = generic_axes(table, manifest)
    case = find_column(table, "case")
    groups, _ = line_groups(valid, others, names=False)
    styles = line_styles([rows for _, rows in groups], others)
    fig = Figure(figsize=(8.6 if others else 8.0, 3.3), layout="constrained")
    axes = fig.subplots(1, 2, sharex=True)
    legs = sorted({round(float(v), 9) for v in valid["leg_length"]}) if "leg_length" in valid else []
    for ax, (name, level), title in zip(axes, [("delta2", 1.0), ("V", 0.0)],
                                         [r"(a) $\delta^2$", r"(b) $V(\theta_{3f})$"]):
        quantity = find_column(table, name)
        ax.set_title(title, loc="left")
        ax.set_xlabel(axis_label(x))
        ax.set_ylabel(LABELS[name])
        if quantity is None or valid.empty:
            no_data(ax)
            continue
        for (colour, style), (label, rows) in zip(styles, groups):
            rows = rows.sort_values(x)
            ax.plot(rows[x], rows[quantity], color=colour, linestyle=style, label=label, zorder=2)
            if case is not None:
                mark_cases(ax, rows[x], rows[quantity], rows[case], colour)
        reference_line(ax, level)
        if x == "radius":
            if len(legs) > 1:  # each line's own leg length, unlabelled: the legend names the lines
                for leg in legs:
                    mark_leg_length(ax, leg, label=False)
            else:
                mark_leg_length(ax, leg_length(manifest), label=ax is axes[0])
    lines, _ = axes[0].get_legend_handles_labels()
    header = [legend_header(", ".join(coordinate_name(o) for o in others) + ":")] if others else []
    handles = header + lines
    if x == "radius" and len(legs) > 1:
        handles.append(Line2D([], [], color="0.25", linestyle="--", linewidth=0.9,
                              label="$l$: each line's leg length at impact"))
    if case is not None:
        handles += case_marker_handles(set(valid[case].dropna()))
    failed = table.drop(valid.index)
    if not failed.empty:
        for ax in axes:
            mark_failed(ax, failed[x])
        handles.append(failed_handle())
    fig.legend(handles=handles, loc="outside right upper", handlelength=1.8)
    return fig


@FIGURES.caption("stability", generic=True)
def stability_overview_finding(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> str:
    """Where delta2 crosses 1 along the x coordinate, per combination of the others; case counts."""
    table = stability_table(tables)
    valid = ok_rows(table)
    x, others = generic_axes(table, manifest)
    d2 = find_column(table, "delta2")
    if valid.empty or d2 is None:
        return "No valid points."
    name, unit = SYMBOLS.get(x, x.replace("_", " ")), unit_of(x)
    groups, total = line_groups(valid, others, limit=None)
    clauses = []
    for label, rows in groups:
        where = crossings(rows[x], rows[d2], level=1.0)
        group = f" for {label}" if label else ""
        clauses.append(f"at {name} = {crossing_text(where, unit or '')}{group}" if where else f"nowhere{group}")
    sentences = ["δ² crosses 1 " + "; ".join(clauses) + "."]
    at_leg = [float(row[d2]) for _, rows in groups for _, row in rows.iterrows()
              if x == "radius" and "leg_length" in rows and abs(float(row[x]) - float(row["leg_length"])) < 1e-9]
    if at_leg:
        if max(abs(v - 1.0) for v in at_leg) < 5e-5:
            sentences.append("At R = l itself δ² is 1, as the paper has it.")
        else:
            side = "below" if max(at_leg) < 1 else "above" if min(at_leg) > 1 else "on either side of"
            sentences.append(f"At R = l itself δ² is {value_span(min(at_leg), max(at_leg), '.4f')}, {side} 1 "
                             "(the paper has δ² = 1 there).")
    if x == "radius" and "leg_length" in others:
        edge = [(float(rows["leg_length"].iloc[0]), crossings(rows[x], rows[d2], level=1.0)) for _, rows in groups]
        above = [where[0] - leg for leg, where in edge if where]
        if above:
            mm = [round(1e3 * value, 3) + 0.0 for value in (min(above), max(above))]  # + 0.0: no "-0"
            sentences.append(f"The first crossing lies {value_span(*mm, '.2g', 'mm')} above the leg length of "
                             "its line.")
    if (case := find_column(table, "case")) is not None:
        sentences.append(f"Cases over the valid points: {describe_counts(case_counts(valid[case]))}.")
    if total > MAX_LINES:
        sentences.append(f"The figure shows {MAX_LINES} of the {total} combinations of "
                         f"{join_words([coordinate_name(o) for o in others])}.")
    return " ".join(sentences)
