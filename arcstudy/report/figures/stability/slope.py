"""Fig. 8: the terms of the Poincaré return map's slope (δ_ss, δ_σ, δ², and V) against the foot
radius, one line per step angle, and where they cross 1."""

from __future__ import annotations

from collections.abc import Mapping

import pandas as pd
from matplotlib.figure import Figure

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
    line_colours,
    mark_cases,
    mark_failed,
    mark_leg_length,
    no_data,
    reference_line,
)
from ...registry import FigureSet
from ...tables import (
    LABELS,
    axis_label,
    find_column,
    leg_length,
    ok_rows,
)
from ..common import (
    crossing_text,
    groups_by,
    radius_limits,
    stability_table,
)

FIGURES = FigureSet("stability")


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
    axes[0].set_xlim(radius_limits(table[radius]))

    lines, _ = axes[0].get_legend_handles_labels()
    handles = ([legend_header("step angle:")] if step else []) + lines
    if case is not None:
        handles += case_marker_handles(set(valid[case].dropna()))
    if not failed.empty:
        handles.append(failed_handle())
    fig.legend(handles=handles, loc="outside upper center", ncol=len(handles),
               columnspacing=1.1, handlelength=1.8, handletextpad=0.5)
    return fig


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
