"""The stability study's figures: Fig. 8 (the return map's slope against R per step angle),
Fig. 9 (the stability property about the leg length) and the generic figure of any stability sweep."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from ..findings import (
    CASE_WORDS,
    case_counts,
    case_intervals,
    crossings,
    describe_counts,
    describe_interval,
    join_words,
    value_span,
)
from ..plotting import (
    case_marker_handles,
    failed_handle,
    legend_header,
    line_colours,
    mark_cases,
    mark_failed,
    mark_leg_length,
    no_data,
    reference_line,
    shade_cases,
    symmetric_limits,
)
from ..manifest import gait_of
from ..registry import FigureSet
from ..tables import (
    LABELS,
    SYMBOLS,
    axis_label,
    column,
    find_column,
    leg_length,
    ok_rows,
    sorted_valid,
    unit_of,
)
from .common import (
    coordinate_name,
    line_styles,
    crossing_text,
    generic_axes,
    groups_by,
    line_groups,
    MAX_LINES,
    stability_table,
)

FIGURES = FigureSet("stability")


#: Step angles drawn in the paper's Fig. 8 [rad]; Fig. 9 uses 0.24 rad.
PAPER_STEP_ANGLES = (0.04, 0.12, 0.24, 0.40)
FIG09_STEP_ANGLE = 0.24


# --------------------------------------------------------------------------------------------------
# Fig. 8

@FIGURES.paper_figure(
    "fig08", study="stability",
    title="Fig. 8 — Slope of the Poincaré return map",
    shows=("From left to right: δ_ss (the single-support factor), δ_σ (the impact ratio of angular "
           "momenta about the contact point), their product δ² = δ_ss² δ_σ² (the slope of the "
           "return map) and V(θ3f), against the foot radius R, one line per step angle. Markers: "
           "filled = stable cycle, open = unstable cycle, x = no cycle. Dashed: the leg length at "
           "impact; thin solid: δ = 1 and V = 0."),
    paper=("δ_ss, δ_σ and δ² increase with R for every step angle from 0.04 to 0.40 rad; δ² "
           "reaches 1 at R = 0.8 m, the leg length at impact: the cyclic motion is stable for "
           "R < 0.8 m and not stable for R ≥ 0.8 m."),
)
def fig08_poincare_slope(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> Figure:
    """Fig. 8: delta_ss, delta_sigma, delta2 and V against R, one line per step angle."""
    table = stability_table(tables)
    valid = ok_rows(table)
    failed = table.drop(valid.index)
    radius = find_column(table, "radius")
    step = find_column(table, "step_angle")
    case = find_column(table, "case")
    groups = groups_by(valid, step)
    colours = line_colours(len(groups))
    colour_of = {value: colour for colour, (value, _) in zip(colours, groups)}
    l_impact = leg_length(manifest)

    fig = Figure(figsize=(11, 3.4), layout="constrained")
    axes = fig.subplots(1, 4, sharex=True)
    panels = [("delta_ss", 1.0), ("delta_sigma", 1.0), ("delta2", 1.0), ("V", 0.0)]
    titles = [r"(a) $\delta_{ss}$", r"(b) $\delta_{\sigma}$", r"(c) $\delta^2$", r"(d) $V(\theta_{3f})$"]
    for ax, (name, level), title in zip(axes, panels, titles):
        quantity = find_column(table, name)
        ax.set_title(title, loc="left")
        ax.set_xlabel(axis_label(radius))
        ax.set_ylabel(axis_label(quantity) if quantity else LABELS.get(name, name))
        if quantity is None or valid.empty:
            no_data(ax, "no data" if quantity is None else "no valid points")
            continue
        for colour, (value, rows) in zip(colours, groups):
            rows = rows.sort_values(radius)
            label = f"{value:.2f} rad" if value is not None else None
            ax.plot(rows[radius], rows[quantity], color=colour, label=label, zorder=2)
            if case is not None:
                mark_cases(ax, rows[radius], rows[quantity], rows[case], colour)
        for value, rows in groups_by(failed, step):
            mark_failed(ax, rows[radius], colour_of.get(value, "0.35"))
        reference_line(ax, level)
        mark_leg_length(ax, l_impact, label=ax is axes[0])
    axes[0].set_xlim(_radius_limits(table[radius]))

    lines, _ = axes[0].get_legend_handles_labels()
    handles = ([legend_header("step angle:")] if step else []) + lines
    if case is not None:
        handles += case_marker_handles(set(valid[case].dropna()))
    if not failed.empty:
        handles.append(failed_handle())
    fig.legend(handles=handles, loc="outside upper center", ncol=len(handles),
               columnspacing=1.1, handlelength=1.8, handletextpad=0.5)
    return fig


def _radius_limits(radii: pd.Series) -> tuple[float, float]:
    lo, hi = float(np.nanmin(radii)), float(np.nanmax(radii))
    pad = 0.02 * (hi - lo if hi > lo else 1.0)
    return lo - pad, hi + pad


@FIGURES.caption("fig08")
def fig08_finding(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> str:
    """Where delta2 and delta_sigma cross 1 per step angle, the sign of V above, the case counts."""
    table = stability_table(tables)
    valid = ok_rows(table)
    radius, step = find_column(table, "radius"), find_column(table, "step_angle")
    l_impact = leg_length(manifest)
    sentences = [_edge_sentence(valid, radius, step, "delta2", "δ²", l_impact)]
    if find_column(table, "delta_sigma") is not None:
        sentences.append(_edge_sentence(valid, radius, step, "delta_sigma", "δ_σ", l_impact))
    sentences.append(_v_above_edge_sentence(valid, radius, step))
    if (case := find_column(table, "case")) is not None and not valid.empty:
        sentences.append(f"Cases over the valid points: {describe_counts(case_counts(valid[case]))}.")
    return " ".join(s for s in sentences if s)


def _edge_sentence(valid: pd.DataFrame, radius: str, step: str | None, name: str, symbol: str,
                   leg: float | None = None) -> str:
    """``"δ² crosses 1 at R = 0.80 m for step angle 0.04 rad, 0.81 m for 0.12 rad …"``.

    With ``leg`` (the leg length at impact [m]), adds how far the crossings lie from it.
    """
    quantity = find_column(valid, name)
    if quantity is None or valid.empty:
        return ""
    crossing, missing, first = [], [], []
    for value, rows in groups_by(valid, step):
        where = crossings(rows[radius], rows[quantity], level=1.0)
        if where:
            at = crossing_text(where)
            crossing.append(f"{at} for step angle {value:.2f} rad" if not crossing and value is not None
                            else f"{at} for {value:.2f} rad" if value is not None else at)
            first.append(where[0])
        else:
            y = rows[quantity].astype(float)
            group = f"step angle {value:.2f} rad" if value is not None else "the sweep"
            missing.append(f"{group} ({symbol}: {value_span(y.min(), y.max(), '.4g')})")
    parts = []
    if crossing:
        sentence = f"{symbol} crosses 1 at R = " + join_words(crossing)
        if leg is not None:
            offset = max(abs(r - leg) for r in first)
            sentence += (f", within {offset:.2g} m of the leg length at impact l = {leg:.2f} m"
                         if offset > 0 else f", at the leg length at impact l = {leg:.2f} m")
        parts.append(sentence + ".")
    if missing:
        r = valid[radius].astype(float)
        parts.append(f"{symbol} does not cross 1 over R = {r.min():.2f}–{r.max():.2f} m for "
                     + join_words(missing) + ".")
    return " ".join(parts)


def _v_above_edge_sentence(valid: pd.DataFrame, radius: str, step: str | None) -> str:
    """Sign of V at the valid points above each step angle's first delta2 = 1 crossing."""
    v, d2 = find_column(valid, "V"), find_column(valid, "delta2")
    if v is None or d2 is None or valid.empty:
        return ""
    above_v, below_v = [], []
    for _, rows in groups_by(valid, step):
        where = crossings(rows[radius], rows[d2], level=1.0)
        if not where:
            continue
        r = rows[radius].astype(float)
        above_v.append(rows.loc[r > where[0], v].astype(float))
        below_v.append(rows.loc[r < where[0], v].astype(float))
    if not above_v:
        return ""
    above, below = pd.concat(above_v).dropna(), pd.concat(below_v).dropna()
    return (f"Below the crossing V > 0 at {int((below > 0).sum())} of {len(below)} valid points; "
            f"above it V < 0 at {int((above < 0).sum())} of {len(above)}"
            f"{' (so the cycle there is unstable, not absent)' if len(above) and (above < 0).all() else ''}.")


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
    ax_v.set_xlim(_radius_limits(table[radius]))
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
