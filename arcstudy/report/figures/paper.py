"""The report's figures: one function per paper figure, one caption (finding) function each.

Each figure function takes ``(tables, manifest)`` — the result directory's tables by name and its
manifest — and returns a ``matplotlib.figure.Figure``; each caption function takes the same and
returns what the tool finds, as plain text computed from the data. See :mod:`.registry` for how
they are matched to result directories and how to add one. Figs 3, 4 and 11 read the simulation
study's ``simulation`` and ``trajectory`` tables, Figs 5–6 the ``com`` study, Fig. 7 ``profile``,
Fig. 10 ``basin``, Fig. 12 ``energy``, Table 2 ``calibration``; Table 1 reads only the manifest's
resolved config, so any result directory named ``table01-…`` (or ``fig03-table01-…``) gets it.

Only rows with ``status == "ok"`` are plotted; the report adds to every caption how many points
failed and why.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from ...analysis.simple_model import simple_model_step
from ...model.drawing import stick_segments
from ...model.paper import PAPER_XI_C
from ...model.params import RobotParams, robot_from_config
from ..findings import (
    CASE_WORDS,
    NEUTRAL_RATIO_TOL,
    case_counts,
    case_intervals,
    crossings,
    describe_counts,
    describe_interval,
    join_words,
    monotone_share,
    run_convergence,
    value_near,
    value_span,
)
from ..plotting import (
    FAILED_COLOUR,
    FATE_COLOURS,
    arrow,
    case_marker_handles,
    draw_stick_figure,
    ensure_span,
    failed_handle,
    legend_header,
    line_colours,
    mark_cases,
    mark_failed,
    mark_leg_length,
    no_data,
    radius_colorbar,
    radius_colour,
    radius_norm,
    reference_line,
    shade_cases,
    stick_legend_handles,
    symmetric_limits,
)
from ..registry import caption, expected_outcome, generic_figure, paper_figure
from ..tables import (
    LABELS,
    SYMBOLS,
    XI_UNIT,
    XI_UNIT_TEX,
    axis_label,
    column,
    config_value,
    find_column,
    leg_length,
    ok_rows,
    sorted_valid,
    sweep_axes,
    valid_rows,
    unit_of,
)

#: Step angles drawn in the paper's Fig. 8 [rad]; Fig. 9 uses 0.24 rad.
PAPER_STEP_ANGLES = (0.04, 0.12, 0.24, 0.40)
FIG09_STEP_ANGLE = 0.24


# --------------------------------------------------------------------------------------------------
# shared by the stability figures

def stability_table(tables: Mapping[str, pd.DataFrame]) -> pd.DataFrame:
    """The stability study's table (``tables["stability"]``, else the only table)."""
    if "stability" in tables:
        return tables["stability"]
    if len(tables) == 1:
        return next(iter(tables.values()))
    raise KeyError(f"no 'stability' table among {sorted(tables)}")


def _groups(table: pd.DataFrame, by: str | None) -> list[tuple[float | None, pd.DataFrame]]:
    """Rows grouped by the value of ``by`` (rounded, so 0.24 and 0.24000000001 group together)."""
    if by is None:
        return [(None, table)]
    keys = table[by].astype(float).round(9)
    return [(float(k), rows) for k, rows in table.groupby(keys, sort=True)]


def _crossing_text(values: list[float], unit: str = "m") -> str:
    return join_words([f"{v:.2f}" for v in values]) + f" {unit}"


def _fmt(value: float) -> str:
    return f"{value:.2f}" if abs(value) >= 0.01 or value == 0 else f"{value:.2g}"


# --------------------------------------------------------------------------------------------------
# Fig. 8

@paper_figure(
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
    groups = _groups(valid, step)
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
        for value, rows in _groups(failed, step):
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


@caption("fig08")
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
    for value, rows in _groups(valid, step):
        where = crossings(rows[radius], rows[quantity], level=1.0)
        if where:
            at = _crossing_text(where)
            crossing.append(f"{at} for step angle {value:.2f} rad" if not crossing and value is not None
                            else f"{at} for {value:.2f} rad" if value is not None else at)
            first.append(where[0])
        else:
            y = rows[quantity].astype(float)
            group = f"step angle {value:.2f} rad" if value is not None else "the sweep"
            missing.append(f"{group} ({symbol} from {y.min():.4g} to {y.max():.4g})")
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
    for _, rows in _groups(valid, step):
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
        fixed = config_value(manifest, "gait", "step_angle")
        return table, float(fixed) if isinstance(fixed, (int, float)) else None
    return table[np.isclose(table[step].astype(float), value)], value


@paper_figure(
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


@caption("fig09")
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
        sentences.append(f"δ² − 1 changes sign at R = {_crossing_text(edge)} "
                         f"(leg length at impact l = {leg_length(manifest):.2f} m).")
    else:
        sentences.append(f"δ² − 1 keeps one sign over R = {r.min():.2f}–{r.max():.2f} m "
                         f"(from {d.min():.3g} to {d.max():.3g}).")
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


# --------------------------------------------------------------------------------------------------
# generic: any stability sweep

#: At most this many lines (combinations of the other sweep coordinates, evenly picked).
MAX_LINES = 8


def _generic_axes(table: pd.DataFrame, manifest: Mapping) -> tuple[str, list[str]]:
    """The x axis of a generic figure and the other swept coordinates (one line per combination).

    x is the foot radius when it is swept (what every study here is about), else the coordinate
    with the most values; the others, outermost first, label the lines.
    """
    axes = sweep_axes(table, manifest.get("config"))
    if not axes:
        return find_column(table, "radius") or table.columns[0], []
    x = "radius" if "radius" in axes else max(axes, key=lambda a: table[a].nunique(dropna=True))
    return x, [a for a in axes if a != x]


def _coordinate_name(name: str) -> str:
    """``"torso.mass"`` -> ``"torso mass"``."""
    return name.replace("_", " ").replace(".", " ")


def _line_label(others: list[str], values: tuple, names: bool = True) -> str | None:
    """``"leg length 0.7 m, torso mass 10 kg"`` (``names=False``: ``"0.7 m, 10 kg"``, for a legend
    whose header names the coordinates) for one combination of the other coordinates."""
    if not others:
        return None
    parts = []
    for name, value in zip(others, values):
        unit = unit_of(name)
        parts.append((f"{_coordinate_name(name)} " if names else "") + f"{value:.3g}"
                     + (f" {unit}" if unit not in (None, "-") else ""))
    return ", ".join(parts)


def _line_groups(table: pd.DataFrame, others: list[str], limit: int | None = MAX_LINES, names: bool = True
                 ) -> tuple[list[tuple[str | None, pd.DataFrame]], int]:
    """The rows of each combination of the other coordinates (rounded, so 0.24 and 0.24000000001
    are one value) with its label, at most ``limit`` of them evenly picked, and how many
    combinations there are."""
    if not others:
        return [(None, table)], 1
    keys = [table[name].astype(float).round(9) for name in others]
    groups = [(_line_label(others, key if isinstance(key, tuple) else (key,), names), rows)
              for key, rows in table.groupby(keys, sort=True)]
    total = len(groups)
    if limit is not None and total > limit:
        groups = [groups[i] for i in np.linspace(0, total - 1, limit).round().astype(int)]
    return groups, total


@generic_figure(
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
    x, others = _generic_axes(table, manifest)
    case = find_column(table, "case")
    groups, _ = _line_groups(valid, others, names=False)
    colours = line_colours(len(groups))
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
        for colour, (label, rows) in zip(colours, groups):
            rows = rows.sort_values(x)
            ax.plot(rows[x], rows[quantity], color=colour, label=label, zorder=2)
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
    header = [legend_header(", ".join(_coordinate_name(o) for o in others) + ":")] if others else []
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


@caption("stability", generic=True)
def stability_overview_finding(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> str:
    """Where delta2 crosses 1 along the x coordinate, per combination of the others; case counts."""
    table = stability_table(tables)
    valid = ok_rows(table)
    x, others = _generic_axes(table, manifest)
    d2 = find_column(table, "delta2")
    if valid.empty or d2 is None:
        return "No valid points."
    name, unit = SYMBOLS.get(x, x.replace("_", " ")), unit_of(x)
    groups, total = _line_groups(valid, others, limit=None)
    clauses = []
    for label, rows in groups:
        where = crossings(rows[x], rows[d2], level=1.0)
        group = f" for {label}" if label else ""
        clauses.append(f"at {name} = {_crossing_text(where, unit or '')}{group}" if where else f"nowhere{group}")
    sentences = ["δ² crosses 1 " + "; ".join(clauses) + "."]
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
                         f"{join_words([_coordinate_name(o) for o in others])}.")
    return " ".join(sentences)


# ==================================================================================================
# Figs 3-7 and 10-12, Tables 1-2: the simulation, CoM, profile, basin, energy and calibration studies

#: Radii the paper shows in its stick diagrams (Fig. 3), time responses (Fig. 4) and convergence
#: runs (Fig. 11) [m].
FIG03_RADII = (0.0, 0.2, 0.5, 0.7)
FIG04_RADIUS = 0.5
FIG11_RADII = (0.0, 0.5, 0.8, 1.3)
#: Frames per step in the stick diagrams.
STICK_FRAMES = 8
#: Most samples drawn per line of a long time series (evenly strided; keeps the SVG small).
MAX_LINE_SAMPLES = 3000
#: Table 2 of the paper: torso angle at impact [rad] per foot radius [m], chosen so that every
#: cycle has xi_c(th3_f) = 16.27 (docs/model.md §8).
PAPER_TABLE2 = {0.0: -0.060, 0.1: -0.051, 0.2: -0.043, 0.3: -0.034, 0.4: -0.026,
                0.5: -0.018, 0.6: -0.011, 0.7: -0.004, 0.8: 0.002}


def table_named(tables: Mapping[str, pd.DataFrame], name: str) -> pd.DataFrame:
    """``tables[name]``, with an error that lists the tables there are."""
    if name in tables:
        return tables[name]
    raise KeyError(f"no {name!r} table among {sorted(tables)}")


def robot_for(manifest: Mapping, radius: float | None = None) -> RobotParams:
    """The robot of a result directory, from its resolved config's ``robot`` section.

    Missing keys keep their declared defaults; ``radius`` [m] overrides the config's.
    """
    section = (manifest.get("config") or {}).get("robot")
    return robot_from_config(section) if radius is None else robot_from_config(section, radius=float(radius))


def _points_near(frame: pd.DataFrame, targets) -> list[tuple[int, float]]:
    """``(point, radius)`` of the points whose radius is nearest each target, without repeats."""
    radius = find_column(frame, "radius")
    pairs = frame[["point", radius]].drop_duplicates("point")
    chosen: list[tuple[int, float]] = []
    for target in targets:
        if pairs.empty:
            break
        k = (pairs[radius].astype(float) - target).abs().idxmin()
        point, r = int(pairs.loc[k, "point"]), float(pairs.loc[k, radius])
        if point not in [c[0] for c in chosen]:
            chosen.append((point, r))
    return sorted(chosen, key=lambda c: c[1])


def _stride(n: int, limit: int = MAX_LINE_SAMPLES) -> slice:
    return slice(None, None, max(1, int(np.ceil(n / limit))))


def _status_of(frame: pd.DataFrame, point: int) -> str:
    status = find_column(frame, "status")
    if status is None:
        return "ok"
    values = frame.loc[frame["point"] == point, status].astype(str)
    bad = values[values != "ok"]
    return str(bad.iloc[0]) if len(bad) else "ok"


_ORDINALS = ("first", "second", "third", "fourth", "fifth", "sixth", "seventh", "eighth", "ninth", "tenth")


def step_words(step: int) -> str:
    """The tables number steps from 0: step 1 is ``"the second step"`` (``"step 12"`` past ten)."""
    return f"the {_ORDINALS[step]} step" if 0 <= step < len(_ORDINALS) else f"step {step + 1}"


def _step_of(rows: pd.DataFrame, preferred: int = 1) -> int:
    steps = np.unique(rows["step"].astype(int))
    return preferred if preferred in steps else int(steps.min())


def _q(rows: pd.DataFrame) -> np.ndarray:
    return rows[[f"q_{n}" for n in ("l1", "l2", "th1", "th2", "th3")]].to_numpy(float)


def _frame_rows(rows: pd.DataFrame, n: int = STICK_FRAMES) -> pd.DataFrame:
    """``n`` rows evenly spaced in time over the rows' span (nearest samples, no repeats)."""
    t = rows["t"].to_numpy(float)
    wanted = np.linspace(t.min(), t.max(), n)
    index = np.unique([int(np.argmin(np.abs(t - w))) for w in wanted])
    return rows.iloc[index]


def _fmt_list(values, digits: int = 2, unit: str = "") -> str:
    text = join_words([f"{v:.{digits}f}" for v in values])
    return f"{text} {unit}".rstrip()


# --------------------------------------------------------------------------------------------------
# Fig. 3

@paper_figure(
    "fig03", study="simulation",
    title="Fig. 3 — Stick diagrams of one step",
    shows=("One step of the simulated gait (the second step of each run) for the foot radii "
           "nearest 0, 0.2, 0.5 and 0.7 m, drawn to scale in the world frame, 8 frames evenly "
           "spaced in time: stance leg dark, swing leg light (thigh thick, shank thin, foot arc of "
           "radius R), torso drawn 0.6 m long, stance contact point red."),
    paper="Stick diagrams of walking for R = 0, 0.2, 0.5 and 0.7 m at step angle 0.24 rad.",
)
def fig03_stick_diagrams(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> Figure:
    """Fig. 3: one panel per radius, 8 stick figures of one step, to scale."""
    trajectory = table_named(tables, "trajectory")
    chosen = _points_near(trajectory, FIG03_RADII)
    fig = Figure(figsize=(11, 3.6), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, max(len(chosen), 1)))
    if not chosen:
        no_data(axes[0], "no trajectory")
        return fig
    spans = []
    for ax, (point, r) in zip(axes, chosen):
        rows = trajectory[trajectory["point"] == point]
        step = _step_of(rows)
        rows = rows[rows["step"] == step].sort_values("t")
        robot = robot_for(manifest, r)
        frames = _frame_rows(rows)
        xs = []
        for i, (_, row) in enumerate(frames.iterrows()):
            q = row[[f"q_{n}" for n in ("l1", "l2", "th1", "th2", "th3")]].to_numpy(float)
            segments = stick_segments(robot, q, float(row.get("x_origin", 0.0)))
            draw_stick_figure(ax, segments, alpha=0.45 + 0.55 * i / max(len(frames) - 1, 1), linewidth=0.9)
            xs += [segments["torso_top"][0], segments["hip"][0]]
            xs += [p[0] for leg in segments["legs"] for p in leg["foot_arc"]]
        spans.append((min(xs), max(xs)))
        ax.axhline(0.0, color="0.5", linewidth=0.8, zorder=1)
        ax.set_xlabel("x (world) [m]")
        ax.set_ylabel("height [m]")
        status = _status_of(trajectory, point)
        ax.set_title(f"R = {r:.2f} m, {step_words(step)}" + ("" if status == "ok" else f" ({status})"),
                     loc="left")
    # Same scale in every panel: a common width, each panel centred on its own step.
    half = 0.5 * max(hi - lo for lo, hi in spans) + 0.06
    for ax, (lo, hi) in zip(axes, spans):
        middle = 0.5 * (lo + hi)
        ax.set_xlim(middle - half, middle + half)
        ax.set_ylim(-0.05, 1.48)
        ax.set_aspect("equal", adjustable="box")
    fig.legend(handles=stick_legend_handles(), loc="outside upper center", ncol=5)
    return fig


@caption("fig03")
def fig03_finding(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> str:
    """Radii drawn, step length and duration of the step drawn, lowest swing-foot clearance."""
    trajectory = table_named(tables, "trajectory")
    chosen = _points_near(trajectory, FIG03_RADII)
    if not chosen:
        return "No trajectory to draw."
    parts = []
    for point, r in chosen:
        rows = trajectory[trajectory["point"] == point]
        step = _step_of(rows)
        rows = rows[rows["step"] == step]
        duration = float(rows["t"].max() - rows["t"].min())
        text = f"R = {r:.2f} m: {step_words(step)} lasts {duration:.3f} s"
        if "contact_x" in rows:
            advance = float(rows["contact_x"].max() - rows["contact_x"].min())
            text += f", the stance contact point rolls {advance * 100:.1f} cm"
        if "swing_height" in rows:
            middle = rows[(rows["t"] > rows["t"].min() + 0.2 * duration)
                          & (rows["t"] < rows["t"].max() - 0.2 * duration)]
            if len(middle):
                text += f", the swing foot clears the ground by ≥ {float(middle['swing_height'].min()) * 100:.1f} cm mid-step"
        parts.append(text)
    sentence = "; ".join(parts) + "."
    shown = [r for _, r in chosen]
    if not np.allclose(sorted(shown), FIG03_RADII[: len(shown)], atol=0.02) or len(shown) < len(FIG03_RADII):
        sentence += f" (Nearest radii available to the paper's {_fmt_list(FIG03_RADII, 1, 'm')}.)"
    return sentence


# --------------------------------------------------------------------------------------------------
# Fig. 4

def _fig04_rows(trajectory: pd.DataFrame) -> tuple[pd.DataFrame, float, int]:
    """The last two simulated steps of the point nearest R = 0.5 m, with physical-leg columns."""
    (point, r), = _points_near(trajectory, (FIG04_RADIUS,))
    rows = trajectory[trajectory["point"] == point].sort_values("t").copy()
    steps = np.unique(rows["step"].astype(int))
    rows = rows[rows["step"].isin(steps[-2:])]
    even = (rows["step"].astype(int) % 2 == 0).to_numpy()
    phi1 = rows["q_th3"].to_numpy(float)
    phi2 = (rows["q_th3"] + rows["q_th2"] - rows["q_th1"]).to_numpy(float)
    l1, l2 = rows["q_l1"].to_numpy(float), rows["q_l2"].to_numpy(float)
    # Leg A is the stance leg on even steps: absolute angles and lengths follow the physical legs,
    # so they are continuous through the impacts where q's leg labels swap.
    rows["phi_A"], rows["phi_B"] = np.where(even, phi1, phi2), np.where(even, phi2, phi1)
    rows["l_A"], rows["l_B"] = np.where(even, l1, l2), np.where(even, l2, l1)
    alpha = (rows["q_th3"] - rows["q_th1"]).to_numpy(float) + np.pi
    rows["torso"] = np.angle(np.exp(1j * alpha))
    rows["dtorso"] = (rows["dq_th3"] - rows["dq_th1"]).to_numpy(float)
    rate = np.full(len(rows), np.nan)
    if "swing_height" in rows:
        for _, part in rows.groupby("step"):
            if len(part) > 2:
                position = rows.index.get_indexer(part.index)
                rate[position] = np.gradient(part["swing_height"].to_numpy(float), part["t"].to_numpy(float))
    rows["dswing_height"] = rate
    return rows, r, int(point)


@paper_figure(
    "fig04", study="simulation",
    title="Fig. 4 — Time responses of the cyclic motion at R = 0.5 m",
    shows=("The last two simulated steps at the foot radius nearest 0.5 m: absolute angles of the "
           "two physical legs (leg A is the stance leg on even steps), torso angle and its rate, leg "
           "lengths, swing-leg tip height and its rate (finite differences). Dotted: impacts."),
    paper="Angles of both legs, torso angle and rate, leg lengths and leg-tip height and its rate over "
          "48.5–50 s: the reference paths are very well tracked.",
)
def fig04_time_responses(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> Figure:
    """Fig. 4: six panels of time responses over the last two steps."""
    trajectory = table_named(tables, "trajectory")
    rows, r, _ = _fig04_rows(trajectory)
    t = rows["t"].to_numpy(float)
    fig = Figure(figsize=(11, 5.2), layout="constrained")
    axes = fig.subplots(2, 3, sharex=True).ravel()
    leg_a, leg_b = "#1f4e79", "#b3470c"
    panels = [
        ("(a) absolute leg angles", "angle [rad]", [("phi_A", leg_a, "leg A"), ("phi_B", leg_b, "leg B")]),
        ("(b) torso angle", "torso angle [rad]", [("torso", "0.2", None)]),
        ("(c) torso angular velocity", "torso rate [rad/s]", [("dtorso", "0.2", None)]),
        ("(d) leg lengths", "leg length [m]", [("l_A", leg_a, None), ("l_B", leg_b, None)]),
        ("(e) swing-leg tip height", "height [m]", [("swing_height", "0.2", None)]),
        ("(f) swing-leg tip vertical velocity", "velocity [m/s]", [("dswing_height", "0.2", None)]),
    ]
    # Smallest y-span per panel, so a (nearly) constant signal is not drawn as round-off noise
    # with 15-digit tick labels.
    min_spans = [1e-3, 1e-4, 1e-3, 1e-3, 1e-3, 1e-3]
    starts = rows.groupby("step")["t"].min().to_numpy(float)[1:]
    for ax, (title, ylabel, lines), min_span in zip(axes, panels, min_spans):
        ax.set_title(title, loc="left")
        ax.set_ylabel(ylabel)
        drawn = False
        for name, colour, label in lines:
            if name in rows and np.isfinite(rows[name].to_numpy(float)).any():
                # break the line at impacts (values jump there)
                for _, part in rows.groupby("step"):
                    ax.plot(part["t"], part[name], color=colour, label=label)
                    label = None
                drawn = True
        if not drawn:
            no_data(ax, "not in the table")
        else:
            ensure_span(ax, np.concatenate([rows[name].to_numpy(float) for name, _, _ in lines if name in rows]),
                        min_span)
        for start in starts:
            ax.axvline(start, color="0.4", linestyle=":", linewidth=0.8, zorder=1)
    for ax in axes[3:]:
        ax.set_xlabel("time [s]")
    axes[0].set_xlim(t.min(), t.max())
    handles = [Line2D([], [], color=leg_a, label="leg A"), Line2D([], [], color=leg_b, label="leg B"),
               Line2D([], [], color="0.2", label="torso / swing-leg tip"),
               Line2D([], [], color="0.4", linestyle=":", linewidth=0.8, label="impact")]
    fig.legend(handles=handles, loc="outside upper center", ncol=4,
               title=f"R = {r:.2f} m", title_fontsize=8.5)
    return fig


@caption("fig04")
def fig04_finding(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> str:
    """Tracking errors over the steps shown, step duration, torso angle range."""
    trajectory = table_named(tables, "trajectory")
    rows, r, point = _fig04_rows(trajectory)
    steps = sorted(np.unique(rows["step"].astype(int)))
    errors = [c for c in ("err_h1", "err_h2", "err_h3", "err_h4") if c in rows]
    parts = [f"R = {r:.2f} m, steps {join_words([str(s + 1) for s in steps])} of the run (counted from 1)"]
    if errors:
        worst = {c: float(np.nanmax(np.abs(rows[c].to_numpy(float)))) for c in errors}
        names = {"err_h1": "interlink angle", "err_h2": "torso angle", "err_h3": "stance leg length",
                 "err_h4": "swing leg length"}
        units = {"err_h1": "rad", "err_h2": "rad", "err_h3": "m", "err_h4": "m"}
        parts.append("max |e| over these steps: " + ", ".join(
            f"{names[c]} {worst[c]:.2g} {units[c]}" for c in errors))
    durations = rows.groupby("step")["t"].agg(lambda s: s.max() - s.min())
    parts.append(f"step durations {_fmt_list(durations.to_numpy(float), 3, 's')}")
    parts.append(f"torso angle {value_span(rows['torso'].min(), rows['torso'].max(), '.4f', 'rad')}")
    sentence = "; ".join(parts) + "."
    if "simulation" in tables and "tracking_error" in tables["simulation"]:
        sim = tables["simulation"]
        err = sim.loc[sim["point"] == point, "tracking_error"].astype(float)
        if err.notna().any():
            sentence += (f" Largest tracking error of any step of this run: {err.max():.2g} "
                         f"(first step {err.iloc[0]:.2g}, last {err.iloc[-1]:.2g}).")
    return sentence


# --------------------------------------------------------------------------------------------------
# Fig. 11

def _fig11_points(tables: Mapping[str, pd.DataFrame]) -> tuple[pd.DataFrame, list[tuple[int, float]]]:
    simulation = table_named(tables, "simulation")
    return simulation, _points_near(simulation, FIG11_RADII)


def _xi_runs(simulation: pd.DataFrame, point: int) -> tuple[pd.DataFrame, float | None]:
    rows = simulation[simulation["point"] == point].sort_values("step")
    xi_c = rows["xi_c"].astype(float).dropna() if "xi_c" in rows else pd.Series(dtype=float)
    return rows, (float(xi_c.iloc[0]) if len(xi_c) else None)


def _diverging_above_leg(simulation: pd.DataFrame, chosen: list[tuple[int, float]], manifest: Mapping) -> set[int]:
    """The runs above the leg length whose ξ deviation grows step after step: what the paper
    expects there (R = 1.3 m diverges), whatever ends them (the speed-up makes the stance foot
    lift off)."""
    leg = leg_length(manifest)
    found = set()
    for point, r in chosen:
        if r > leg:
            runs, xi_c = _xi_runs(simulation, point)
            ratio, _ = run_convergence(runs["xi_sim"].to_numpy(float), xi_c)
            if np.isfinite(ratio) and ratio > 1 + NEUTRAL_RATIO_TOL:
                found.add(int(point))
    return found


def _zoom_to(ax, pieces: list[np.ndarray], axis: str = "y", margin: float = 0.08) -> None:
    """Limit one axis to the range of ``pieces`` (the runs that stay in view) plus a margin."""
    values = np.concatenate([np.asarray(p, float).ravel() for p in pieces]) if pieces else np.array([])
    values = values[np.isfinite(values)]
    if values.size == 0:
        return
    lo, hi = float(values.min()), float(values.max())
    pad = margin * (hi - lo) if hi > lo else 0.05 * max(abs(hi), 1e-9)
    (ax.set_ylim if axis == "y" else ax.set_xlim)(lo - pad, hi + pad)


@paper_figure(
    "fig11", study="simulation",
    title="Fig. 11 — Convergence of the full-order simulation from a perturbed start",
    shows=("For the radii nearest 0, 0.5, 0.8 and 1.3 m (one colour each): (a) θ3 against time, "
           "(b) the phase portrait θ3' against θ3, (c) pre-impact ξ per step from the simulation "
           "(line) and the analytic map's one-step prediction (open markers), (d) |ξ_k − ξ_c| (or "
           "|ξ_k+1 − ξ_k| where there is no cycle) on a log scale: a straight line of slope log δ²."),
    paper=("Over 100 steps R = 0 and 0.5 m converge (0.5 m more slowly), R = 0.8 m is neutral (the "
           "motion stays where it starts) and R = 1.3 m diverges."),
)
def fig11_convergence(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> Figure:
    """Fig. 11: th3' at each impact, phase portraits, xi per step (simulation vs map) and its deviation."""
    simulation, chosen = _fig11_points(tables)
    trajectory = tables.get("trajectory")
    fig = Figure(figsize=(11, 3.4), layout="constrained")
    axes = fig.subplots(1, 4)
    titles = [r"(a) $\dot\theta_3$ just before each impact", r"(b) phase portrait", r"(c) pre-impact $\xi$ per step",
              r"(d) deviation per step"]
    for ax, title in zip(axes, titles):
        ax.set_title(title, loc="left")
    colours = line_colours(len(chosen), "plasma")
    handles = []
    # A diverging run (above the leg length) would squash the others: panels (a)-(c) are scaled to
    # the runs that stay bounded, and the diverging one leaves them, with a note where it does.
    diverging = _diverging_above_leg(simulation, chosen, manifest)
    kept: dict[int, list[np.ndarray]] = {0: [], 1: [], 2: []}
    for colour, (point, r) in zip(colours, chosen):
        status = _status_of(simulation, point)
        label = f"R = {r:.2f} m" + ("" if status == "ok" else f" ({status})")
        if point in diverging:
            label = f"R = {r:.2f} m (diverges out of view in a–c" + ("" if status == "ok" else f", then {status}") + ")"
        handles.append(Line2D([], [], color=colour, label=label))
        bounded = point not in diverging
        runs_a = simulation[simulation["point"] == point].sort_values("step")
        if {"t_start", "duration", "dth3_pre"} <= set(runs_a.columns):
            # 100 overlaid swings of th3(t) are unreadable; the rate at each impact shows the trend
            rate = runs_a["dth3_pre"].to_numpy(float)
            axes[0].plot((runs_a["t_start"] + runs_a["duration"]).to_numpy(float), rate, color=colour,
                         linewidth=0.9, marker="o", markersize=1.5)
            if bounded:
                kept[0].append(rate)
        if trajectory is not None and point in set(trajectory["point"]):
            rows = trajectory[trajectory["point"] == point].sort_values("t")
            for _, part in rows.groupby("step"):
                take = _stride(len(part), max(20, MAX_LINE_SAMPLES // max(rows["step"].nunique(), 1)))
                axes[1].plot(part["q_th3"].to_numpy(float)[take], part["dq_th3"].to_numpy(float)[take],
                             color=colour, linewidth=0.6, alpha=0.8)
            if bounded:
                kept[1].append(rows["dq_th3"].to_numpy(float))
        runs, xi_c = _xi_runs(simulation, point)
        k = runs["step"].to_numpy(float)  # NaN for a point that failed before its first step
        xi = runs["xi_sim"].to_numpy(float)
        if bounded:
            kept[2].append(xi)
        axes[2].plot(k, xi, color=colour, linewidth=1.0, marker="o", markersize=1.8)
        if "xi_map" in runs:
            axes[2].plot(k, runs["xi_map"].to_numpy(float), linestyle="none", marker="o", markersize=4,
                         markerfacecolor="none", markeredgecolor=colour, markeredgewidth=0.6)
        if xi_c is not None and np.isfinite(xi_c):
            axes[2].axhline(xi_c, color=colour, linestyle="--", linewidth=0.7)
            deviation, dk = np.abs(xi - xi_c), k
        else:
            deviation, dk = np.abs(np.diff(xi)), k[1:]
        keep = deviation > 0
        axes[3].plot(dk[keep], deviation[keep], color=colour, linewidth=1.0)
    if not chosen:
        for ax in axes:
            no_data(ax)
    if trajectory is None:
        no_data(axes[1], "no trajectory")
    if diverging:
        for ax, pieces in zip(axes[:3], kept.values()):
            _zoom_to(ax, pieces)
    axes[0].set_xlabel("time of impact [s]")
    axes[0].set_ylabel(r"$\dot\theta_{3f}$ [rad/s]")
    axes[1].set_xlabel(r"$\theta_3$ [rad]")
    axes[1].set_ylabel(r"$\dot\theta_3$ [rad/s]")
    axes[1].invert_xaxis()
    axes[2].set_xlabel("step [-]")
    axes[2].set_ylabel(r"$\xi(\theta_{3f})$ " + f"[{XI_UNIT_TEX}]")
    axes[3].set_xlabel("step [-]")
    axes[3].set_ylabel(r"$|\xi_k-\xi_c|$ " + f"[{XI_UNIT_TEX}]")
    axes[3].set_yscale("log")
    handles += [Line2D([], [], color="0.3", marker="o", markersize=2, linewidth=1.0, label="ξ simulated"),
                Line2D([], [], color="0.3", marker="o", markersize=4, markerfacecolor="none",
                       linestyle="none", label="ξ predicted by the map"),
                Line2D([], [], color="0.3", linestyle="--", linewidth=0.7, label=r"$\xi_c$")]
    fig.legend(handles=handles, loc="outside upper center", ncol=len(handles))
    return fig


@expected_outcome("fig11")
def fig11_expected(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> set[int]:
    """The runs above the leg length that diverge: the outcome the paper expects, not a failure."""
    simulation, chosen = _fig11_points(tables)
    return _diverging_above_leg(simulation, chosen, manifest)


@caption("fig11")
def fig11_finding(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> str:
    """Per-step factor of the xi deviation per radius, its trend with R, map agreement, statuses."""
    simulation, chosen = _fig11_points(tables)
    if not chosen:
        return "No simulated runs."
    parts, ratios, worst_map = [], [], []
    for point, r in chosen:
        runs, xi_c = _xi_runs(simulation, point)
        xi = runs["xi_sim"].to_numpy(float)
        ratio, word = run_convergence(xi, xi_c)
        ratios.append((r, ratio))
        status = _status_of(simulation, point)
        run = f"{len(runs)} steps" + ("" if status == "ok" else f", ended “{status}”")
        if status != "ok" and point in _diverging_above_leg(simulation, [(point, r)], manifest):
            run += ", as a diverging run above the leg length does: the outcome the paper expects"
        text = (f"R = {r:.2f} m: the deviation of ξ changes by a factor {ratio:.4f} per step ({word}; "
                f"{run})" if np.isfinite(ratio) else f"R = {r:.2f} m: {word} ({run})")
        parts.append(text)
        if "xi_map" in runs:
            predicted = runs["xi_map"].to_numpy(float)
            both = np.isfinite(predicted) & np.isfinite(xi)
            if both.any():
                worst_map.append(float(np.max(np.abs(predicted[both] - xi[both]) / np.maximum(np.abs(xi[both]), 1e-12))))
    sentences = ["; ".join(parts) + "."]
    converging = [(r, q) for r, q in ratios if np.isfinite(q) and q < 1 - NEUTRAL_RATIO_TOL]
    if len(converging) >= 2:
        slower = all(b[1] >= a[1] for a, b in zip(converging, converging[1:]))
        sentences.append("Among the converging runs, convergence "
                         + ("slows as R grows (the factor rises towards 1)." if slower
                            else "does not slow monotonically with R."))
    if worst_map:
        sentences.append(f"The analytic map predicts each step's ξ from the previous one to within "
                         f"{max(worst_map) * 100:.2g} % (largest relative difference).")
    return " ".join(sentences)


# --------------------------------------------------------------------------------------------------
# Figs 5 and 6

def _com_step_angle(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> float:
    com = tables.get("com")
    if com is not None and "step_angle" in com and com["step_angle"].notna().any():
        return float(com["step_angle"].dropna().iloc[0])
    value = config_value(manifest, "gait", "step_angle")
    return float(value) if isinstance(value, (int, float)) else 0.24


@paper_figure(
    "fig05", study="com",
    title="Fig. 5 — CoM paths over a step: the biped and the simple model",
    shows=("Left: the biped's CoM path over one cyclic step for each foot radius (colour), in the "
           "step frame; the arrow at the right end is the CoM velocity just after impact. Right: the "
           "simple model (rigid legs of the same length at impact, arc feet, all mass at the hip) "
           "for the same radii; arrows: hip velocity direction just before impact (right end) and "
           "just after it (left end). Arrows are drawn in data units, so they are tangent to the paths."),
    paper=("The biped's CoM velocities at impact are all downward, for any R: no flight phase. In the "
           "simple model the velocities are upward for R > ~0.8 m: a contradiction at the impact, or a "
           "flight phase."),
)
def fig05_com_paths(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> Figure:
    """Fig. 5: CoM paths per R with post-impact velocity arrows; simple-model hip paths beside."""
    path = ok_rows(table_named(tables, "com_path"))
    com = ok_rows(tables["com"]) if "com" in tables else None
    radii = np.unique(path["radius"].astype(float).round(9))
    norm = radius_norm(radii)
    leg = leg_length(manifest)
    step_angle = _com_step_angle(tables, manifest)
    fig = Figure(figsize=(11, 3.6), layout="constrained")
    left, right = fig.subplots(1, 2)
    left.set_title("(a) the biped: CoM path, post-impact velocity", loc="left")
    right.set_title(f"(b) simple model, l = {leg:.2f} m: hip path, impact velocities", loc="left")
    span = float(path["x_G"].max() - path["x_G"].min()) if len(path) else 0.2
    speeds = np.hypot(com["vx_post"], com["vy_post"]).to_numpy(float) if com is not None and len(com) else np.array([1.0])
    tau = 0.12 * span / max(float(np.nanmax(speeds)), 1e-9)
    for r in radii:
        colour = radius_colour(norm, r)
        rows = path[np.isclose(path["radius"].astype(float), r)].sort_values("x_G")
        left.plot(rows["x_G"], rows["y_G"], color=colour)
        if com is not None:
            post = com[np.isclose(com["radius"].astype(float), r)]
            if len(post) and len(rows):
                end = rows.iloc[-1]
                arrow(left, (end["x_G"], end["y_G"]), (tau * post["vx_post"].iloc[0], tau * post["vy_post"].iloc[0]),
                      colour, width=0.9, head=5)
        model = simple_model_step(r, leg, step_angle)
        right.plot(model.x, model.y, color=colour)
        length = 0.12 * (model.x.max() - model.x.min())
        arrow(right, (model.x[-1], model.y[-1]), length * model.pre_impact, colour, width=0.9, head=5)
        arrow(right, (model.x[0], model.y[0]), length * model.post_impact, colour, width=0.9, head=5)
    if path.empty:
        no_data(left)
    for ax in (left, right):
        ax.set_xlabel("x (step frame) [m]")
        ax.margins(x=0.12, y=0.12)
    left.set_ylabel(r"CoM height $y_G$ [m]")
    right.set_ylabel(r"hip (= CoM) height $y_H$ [m]")
    radius_colorbar(fig, [left, right], norm)
    return fig


@caption("fig05")
def fig05_finding(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> str:
    """CoM height variation per R, and the simple model's sign of the impact vertical velocities."""
    path = ok_rows(table_named(tables, "com_path"))
    leg = leg_length(manifest)
    step_angle = _com_step_angle(tables, manifest)
    radii = np.unique(path["radius"].astype(float).round(9))
    if not len(radii):
        return "No CoM paths."
    drops = path.groupby(path["radius"].astype(float).round(9))["y_G"].agg(lambda y: y.max() - y.min())
    sentences = [f"The biped's CoM height varies by {drops.iloc[0] * 1000:.1f} mm over the step at "
                 f"R = {drops.index[0]:.2f} m and {drops.iloc[-1] * 1000:.1f} mm at R = {drops.index[-1]:.2f} m "
                 f"(peak height from {path['y_G'].max():.3f} m)."]
    models = [simple_model_step(r, leg, step_angle) for r in radii]
    up_pre = [m.radius for m in models if m.pre_vertical > 1e-12]
    if up_pre:
        sentences.append(f"In the simple model the hip moves up just before impact for R > l: at "
                         f"{len(up_pre)} of {len(models)} radii, from R = {min(up_pre):.2f} m "
                         f"(l = {leg:.2f} m).")
    else:
        sentences.append(f"In the simple model the hip moves down just before impact at every radius shown "
                         f"(all R ≤ l = {leg:.2f} m).")
    return " ".join(sentences)


@paper_figure(
    "fig06", study="com",
    title="Fig. 6 — CoM velocity at impact",
    shows=("The biped's CoM velocity just before (filled) and just after (open) impact on the cycle, "
           "one pair per foot radius (colour), joined by a line: horizontal component on x, vertical "
           "on y."),
    paper="The vertical CoM velocities before the impact are always directed downward (R = 0 to 1).",
)
def fig06_com_velocity(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> Figure:
    """Fig. 6: (vx, vy) before and after impact, coloured by R."""
    com = ok_rows(table_named(tables, "com")).sort_values("radius")
    norm = radius_norm(com["radius"])
    fig = Figure(figsize=(6.5, 3.8), layout="constrained")
    ax = fig.subplots()
    for _, row in com.iterrows():
        colour = radius_colour(norm, row["radius"])
        ax.plot([row["vx_pre"], row["vx_post"]], [row["vy_pre"], row["vy_post"]], color=colour,
                linewidth=0.7, zorder=2)
        ax.plot(row["vx_pre"], row["vy_pre"], marker="o", color=colour, markersize=5, zorder=3)
        ax.plot(row["vx_post"], row["vy_post"], marker="o", markerfacecolor="white", markeredgecolor=colour,
                markersize=5, markeredgewidth=1.0, zorder=3)
    if com.empty:
        no_data(ax)
    reference_line(ax, 0.0)
    ax.set_xlabel(r"horizontal CoM velocity $\dot x_G$ [m/s]")
    ax.set_ylabel(r"vertical CoM velocity $\dot y_G$ [m/s]")
    radius_colorbar(fig, ax, norm)
    handles = [Line2D([], [], marker="o", color="0.3", linestyle="none", markersize=5, label="before impact"),
               Line2D([], [], marker="o", color="0.3", markerfacecolor="white", linestyle="none",
                      markersize=5, label="after impact")]
    fig.legend(handles=handles, loc="outside upper center", ncol=2)
    return fig


@caption("fig06")
def fig06_finding(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> str:
    """Sign of the pre-impact vertical CoM velocity at every R; the range of the jump."""
    com = valid_rows(tables, "com")
    vy = com["vy_pre"].astype(float)
    r = com["radius"].astype(float)
    down = int((vy < 0).sum())
    sentence = (f"The pre-impact vertical CoM velocity is downward at {down} of {len(com)} radii "
                f"(R = {r.min():.2f}–{r.max():.2f} m; from {vy.min():.3f} to {vy.max():.3f} m/s)")
    if down < len(com):
        sentence += f"; upward at R = {_fmt_list(r[vy >= 0], 2, 'm')}"
    post = com["vy_post"].astype(float)
    sentence += (f". After impact it is {post.min():.3f} to {post.max():.3f} m/s; the horizontal velocity "
                 f"drops from {com['vx_pre'].mean():.3f} to {com['vx_post'].mean():.3f} m/s on average.")
    return sentence


# --------------------------------------------------------------------------------------------------
# Fig. 7

@paper_figure(
    "fig07", study="profile",
    title="Fig. 7 — The analytic solution over the single-support phase",
    shows=("Against θ3 (the step runs from +0.12 to −0.12 rad, left to right): δ_ss(θ3), V(θ3), "
           "I_σ(θ3) (the moment of inertia about the contact point) and ξ(θ3) on the cycle, one "
           "line per foot radius (colour)."),
    paper=("ξ_c(θ3f) = ξ(−0.12) = 16.27 for every cycle (Table 2 calibrates the torso angle for it); "
           "δ_ss(−0.12) is very close to 1; I_σ is always positive and varies little."),
)
def fig07_profiles(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> Figure:
    """Fig. 7: delta_ss, V, I_sigma and xi against th3, one line per R."""
    profile = ok_rows(table_named(tables, "profile"))
    radii = np.unique(profile["radius"].astype(float).round(9))
    norm = radius_norm(radii)
    fig = Figure(figsize=(11, 3.4), layout="constrained")
    axes = fig.subplots(1, 4, sharex=True)
    panels = [("delta_ss", r"(a) $\delta_{ss}(\theta_3)$", r"$\delta_{ss}$ [-]"),
              ("V", r"(b) $V(\theta_3)$", r"$V$ " + f"[{XI_UNIT_TEX}]"),
              ("I_sigma", r"(c) $I_\sigma(\theta_3)$", r"$I_\sigma$ [kg m$^2$]"),
              ("xi", r"(d) $\xi(\theta_3)$ on the cycle", r"$\xi$ " + f"[{XI_UNIT_TEX}]")]
    for ax, (name, title, ylabel) in zip(axes, panels):
        ax.set_title(title, loc="left")
        ax.set_ylabel(ylabel)
        ax.set_xlabel(r"$\theta_3$ [rad]")
        if name not in profile or profile.empty:
            no_data(ax)
            continue
        for r in radii:
            rows = profile[np.isclose(profile["radius"].astype(float), r)].sort_values("th3")
            ax.plot(rows["th3"], rows[name], color=radius_colour(norm, r), linewidth=1.1)
    reference_line(axes[0], 1.0)
    reference_line(axes[1], 0.0)
    if len(profile):
        axes[0].set_xlim(float(profile["th3"].max()), float(profile["th3"].min()))
    radius_colorbar(fig, list(axes), norm)
    return fig


@caption("fig07")
def fig07_finding(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> str:
    """xi at th3_f on each cycle, delta_ss at th3_f, and the range of I_sigma."""
    profile = valid_rows(tables, "profile")
    finals = profile.loc[profile.groupby(profile["radius"].astype(float).round(9))["th3"].idxmin()]
    sentences = []
    xi_f = finals["xi"].astype(float) if "xi" in finals else pd.Series(dtype=float)
    if xi_f.notna().any():
        from ..robots import calibrated_speed, calibrated_to_paper_speed

        speed = calibrated_speed(manifest)
        target = (f"calibrated to a walking speed of {speed:.4g} m/s, not to the paper's ξ_c" if speed is not None
                  else "calibrated to the paper robot's walking speed, not to the paper's ξ_c"
                  if calibrated_to_paper_speed(manifest) else f"paper: {PAPER_XI_C} for all R")
        sentences.append(f"ξ(θ3f) on the cycle is {value_span(xi_f.min(), xi_f.max(), '.2f')} "
                         f"({target}) over {int(xi_f.notna().sum())} radii with a cycle"
                         + (f"; {int(xi_f.isna().sum())} without a cycle" if xi_f.isna().any() else "") + ".")
    d = finals["delta_ss"].astype(float)
    sentences.append(f"δ_ss(θ3f) is {value_span(d.min(), d.max(), '.5f')}.")
    if "I_sigma" in profile:
        i_sigma = profile["I_sigma"].astype(float)
        spread = profile.groupby(profile["radius"].astype(float).round(9))["I_sigma"].agg(
            lambda s: (s.max() - s.min()) / s.mean())
        sentences.append(f"I_σ stays between {i_sigma.min():.3f} and {i_sigma.max():.3f} kg m² "
                         f"({'always positive' if (i_sigma > 0).all() else 'NOT always positive'}); "
                         f"it varies by at most {spread.max() * 100:.1f} % over a step.")
    return " ".join(sentences)


# --------------------------------------------------------------------------------------------------
# Fig. 10

def basin_widths(basin: pd.DataFrame) -> pd.DataFrame:
    """Per radius: xi_min, xi_max, xi_c and the basin width ``xi_max - xi_min`` [(kg m^2 s^-1)^2]."""
    rows = ok_rows(basin).copy()
    rows = rows.assign(radius=rows["radius"].astype(float),
                       width=rows["xi_max"].astype(float) - rows["xi_min"].astype(float))
    return rows.sort_values("radius")


@paper_figure(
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
    handles += _mark_failed_radii(ax, table_named(tables, "basin"))
    ax.set_xlabel(LABELS["radius"])
    ax.set_ylabel(r"pre-impact $\xi(\theta_{3f})$ " + f"[{XI_UNIT_TEX}]")
    fig.legend(handles=handles, loc="outside right upper")
    return fig


def _mark_failed_radii(ax, table: pd.DataFrame) -> list:
    """Crosses at the radii whose point failed (a gap in the curves is otherwise silent); their
    legend handle, or none."""
    failed = table.drop(ok_rows(table).index) if table is not None and "radius" in table else pd.DataFrame()
    if failed.empty:
        return []
    mark_failed(ax, failed["radius"])
    return [failed_handle()]


@caption("fig10")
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


# --------------------------------------------------------------------------------------------------
# Fig. 12

@paper_figure(
    "fig12", study="energy",
    title="Fig. 12 — Energy consumed per cyclic step",
    shows=("Actuator work per cyclic step against the foot radius: ∫|q'ᵀBΓ| dt (absolute work, "
           "the paper's “consumed” energy) and ∫q'ᵀBΓ dt (net work), and the cost of transport "
           "(absolute work / (M g step length), right axis)."),
    paper=("The larger the foot radius, the smaller the energy consumed for the cyclic motion, even "
           "where the motion becomes unstable."),
)
def fig12_energy(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> Figure:
    """Fig. 12: work_abs and work_net against R, cost of transport on a twin axis."""
    energy = ok_rows(table_named(tables, "energy")).sort_values("radius")
    fig = Figure(figsize=(7.0, 3.8), layout="constrained")
    ax = fig.subplots()
    ax_cot = ax.twinx()
    ax_cot.spines["right"].set_visible(True)
    ax_cot.grid(False)
    handles = []
    if energy.empty:
        no_data(ax)
    else:
        (a,) = ax.plot(energy["radius"], energy["work_abs"], color="#1f4e79", marker="o", markersize=3,
                       label="absolute work (consumed)")
        (b,) = ax.plot(energy["radius"], energy["work_net"], color="#1f4e79", linestyle="--", marker="s",
                       markersize=3, label="net work")
        handles += [a, b]
        if "cost_of_transport" in energy:
            (c,) = ax_cot.plot(energy["radius"], energy["cost_of_transport"], color="#b3470c", linestyle=":",
                               marker="^", markersize=3, label="cost of transport")
            handles.append(c)
    reference_line(ax, 0.0)
    mark_leg_length(ax, leg_length(manifest))
    handles.append(ax.get_lines()[-1])
    handles += _mark_failed_radii(ax, table_named(tables, "energy"))
    ax.set_xlabel(LABELS["radius"])
    ax.set_ylabel("work per step [J]")
    ax_cot.set_ylabel("cost of transport [-]", color="#b3470c")
    ax_cot.tick_params(axis="y", colors="#b3470c")
    fig.legend(handles=handles, loc="outside upper center", ncol=2)  # four entries do not fit a 7-inch row
    return fig


@caption("fig12")
def fig12_finding(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> str:
    """Absolute work at R = 0 and 0.75 m, and whether it falls over 0..0.75."""
    energy = valid_rows(tables, "energy")
    r, work = energy["radius"].astype(float), energy["work_abs"].astype(float)
    r0, w0 = value_near(r, work, 0.0)
    r1, w1 = value_near(r, work, 0.75)
    down, n = monotone_share(r, work, lo=0.0, hi=0.75, rising=False)
    sentences = [f"Absolute work per step is {w0:.3g} J at R = {r0:.2f} m and {w1:.3g} J at R = {r1:.2f} m "
                 f"({(w1 - w0) / w0 * 100:+.0f} %)" if w0 else f"Absolute work per step at R = {r0:.2f} m is 0 J"]
    if n:
        sentences[0] += (f"; it falls at {down} of {n} steps in R over 0–0.75 m"
                         + (" (monotone, as the paper says)." if down == n else "."))
    else:
        sentences[0] += "."
    net = energy["work_net"].astype(float)
    sentences.append(f"Net work is {value_span(net.min(), net.max(), '.3g', 'J')}")
    if "cost_of_transport" in energy:
        cot = energy["cost_of_transport"].astype(float)
        sentences[-1] += f"; cost of transport {value_span(cot.min(), cot.max(), '.3g')}"
    sentences[-1] += "."
    return " ".join(sentences)


# --------------------------------------------------------------------------------------------------
# Tables 1 and 2

@paper_figure(
    "table01",
    title="Table 1 — Physical parameters used",
    shows="The robot of this result directory, from its resolved config (every value can be changed there).",
    paper=("m_s = 1 kg, I_s = 0.05 kg m², s = 0.4 m; m_f = 1 kg, f = 0.2 m (I_f illegible); m_T = 15 kg, "
           "S = 0.1 m (I_T illegible); leg length 0.8 m at impact."),
)
def table01_parameters(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> pd.DataFrame:
    """Table 1: link masses, inertias, CoM positions (and from where), leg length and g."""
    robot = robot_for(manifest)
    rows = [
        ("torso", robot.torso_mass, robot.torso_inertia, robot.torso_com, "hip, up the torso (S)"),
        ("thigh (each leg)", robot.thigh_mass, robot.thigh_inertia, robot.thigh_com, "hip, down the leg (f)"),
        ("shank + foot (each leg)", robot.shank_mass, robot.shank_inertia, robot.shank_com,
         "leg tip, up the leg (s)"),
        ("whole robot (M)", robot.total_mass, np.nan, np.nan, ""),
        (f"leg length at impact l = {robot.leg_length:.3g} m", np.nan, np.nan, np.nan, "hip to leg tip"),
        (f"gravity g = {robot.gravity:.3g} m s⁻²", np.nan, np.nan, np.nan, ""),
    ]
    return pd.DataFrame(rows, columns=["link", "mass [kg]", "inertia [kg m²]", "CoM position [m]",
                                       "CoM measured from"])


@caption("table01")
def table01_finding(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> str:
    """Which values differ from the paper's legible Table 1 entries and the readings of docs/model.md §1."""
    robot = robot_for(manifest)
    default = RobotParams()
    changed = [name for name in ("torso_mass", "torso_inertia", "torso_com", "thigh_mass", "thigh_inertia",
                                 "thigh_com", "shank_mass", "shank_inertia", "shank_com", "leg_length", "gravity")
               if not np.isclose(getattr(robot, name), getattr(default, name))]
    text = f"Total mass M = {robot.total_mass:.3g} kg."
    if changed:
        text += " Changed from the paper's values: " + join_words(
            [f"{n.replace('_', ' ')} = {getattr(robot, n):.3g} (paper {getattr(default, n):.3g})" for n in changed]) + "."
    else:
        text += (" All values are the paper's; I_f = 0.01 and I_T = 0.3 kg m² are readings where Table 1 "
                 "is illegible.")
    return text


def calibration_comparison(calibration: pd.DataFrame) -> pd.DataFrame:
    """Table 2 rows: radius, torso angle found, the paper's, their difference, xi_c reached."""
    rows = ok_rows(calibration).sort_values("radius")
    paper = [next((v for k, v in PAPER_TABLE2.items() if np.isclose(k, r, atol=1e-6)), np.nan)
             for r in rows["radius"].astype(float)]
    frame = pd.DataFrame({
        "radius [m]": rows["radius"].astype(float).to_numpy(),
        "torso angle found [rad]": rows["torso_angle"].astype(float).to_numpy(),
        "paper's torso angle [rad]": paper,
    })
    frame["difference [rad]"] = frame["torso angle found [rad]"] - frame["paper's torso angle [rad]"]
    frame[f"ξ_c reached [{XI_UNIT}]"] = rows["xi_c"].astype(float).to_numpy()
    return frame


@paper_figure(
    "table02", study="calibration",
    title="Table 2 — Torso angle at impact per foot radius",
    shows=("For each foot radius, the torso angle at impact the calibration finds so that the cycle "
           "has the target ξ_c(θ3f), next to the paper's, and the ξ_c reached."),
    paper=("Torso angles chosen so that every cycle has ξ_c(θ3f) = 16.27: R 0 → −0.060 rad, 0.1 → −0.051, "
           "0.2 → −0.043, 0.3 → −0.034, 0.4 → −0.026, 0.5 → −0.018, 0.6 → −0.011, 0.7 → −0.004, 0.8 → +0.002."),
)
def table02_calibration(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> pd.DataFrame:
    """Table 2: the calibrated torso angles against the paper's (for the paper's robot only)."""
    from ..robots import is_paper_robot

    calibration = table_named(tables, "calibration")
    frame = calibration_comparison(calibration)
    if not is_paper_robot(manifest):
        frame = frame.drop(columns=["paper's torso angle [rad]", "difference [rad]"])
    if "speed" in calibration:
        frame["cycle speed [m/s]"] = ok_rows(calibration).sort_values("radius")["speed"].astype(float).to_numpy()
    return frame


@caption("table02")
def table02_finding(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> str:
    """Largest difference from the paper's torso angles, the target and the xi_c reached."""
    from ..robots import is_paper_robot

    calibration = table_named(tables, "calibration")
    frame = calibration_comparison(calibration)
    if frame.empty:
        return "No calibrated radii."
    if not is_paper_robot(manifest):
        torso = frame["torso angle found [rad]"]
        text = (f"Another robot than the paper's: its torso angles run from {torso.iloc[0]:+.4f} rad at "
                f"R = {frame['radius [m]'].iloc[0]:.2f} m to {torso.iloc[-1]:+.4f} rad at "
                f"R = {frame['radius [m]'].iloc[-1]:.2f} m; the paper's Table 2 is for its own robot and "
                "is not compared.")
        speed = calibration["speed_target"].astype(float).dropna() if "speed_target" in calibration else []
        if len(speed):
            text += f" Target: a cycle walking at {speed.iloc[0]:.4g} m/s."
        return text
    diff = frame["difference [rad]"].abs()
    target = calibration["xi_target"].astype(float).dropna() if "xi_target" in calibration else pd.Series(dtype=float)
    xi = frame.iloc[:, -1]
    sentences = []
    if diff.notna().any():
        k = diff.idxmax()
        sentences.append(f"The torso angles differ from the paper's by at most {diff.max():.4f} rad "
                         f"(at R = {frame.loc[k, 'radius [m]']:.2f} m; mean |difference| {diff.mean():.4f} rad "
                         f"over {int(diff.notna().sum())} radii).")
        trend = np.sign(np.diff(frame["torso angle found [rad]"].to_numpy(float)))
        sentences.append("Like the paper's, they " + ("increase" if (trend > 0).all() else "do not all increase")
                         + " with R.")
    if len(target):
        sentences.append(f"Target ξ_c = {target.iloc[0]:.4g}; reached {value_span(xi.min(), xi.max(), '.4g')}.")
    return " ".join(sentences)
