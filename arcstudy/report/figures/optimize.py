"""Report section "Choosing the foot radius" (issue 11): the paper's path against the optimised
path at each radius, the Pareto-optimal radii and a recommended radius under the config's weights.

Every ``optimize`` result directory gets these figures (one section per robot / friction).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from ..findings import value_span
from ..plotting import line_colours
from ..manifest import options_of
from ..registry import FigureSet
from ..robots import composed_robot, is_paper_robot
from ..tables import leg_length

FIGURES = FigureSet("optimize")

#: McGeer's radius for a passive walker: a third of the leg length [-, times l].
MCGEER_FRACTION = 1.0 / 3.0
#: The paper's recommendation (§6.5): between a half and three quarters of the leg length.
PAPER_BAND = (0.5, 0.75)
#: The weighted score and the decision are the study's (``studies.optimize_front``): the report
#: reads the tables ``radius_scores`` and ``decision`` it writes, and recommends nothing itself.


def _optimum_rows(tables: Mapping[str, pd.DataFrame]) -> pd.DataFrame:
    table = tables.get("optimize")
    if table is None or table.empty:
        return pd.DataFrame()
    return table[table["status"] == "ok"].sort_values("radius")


#: What each energy measure is, in words.
MEASURE_WORDS = {"total_power": "the paper's eq. 61, ∫|Σ_j P_j| dt",
                 "actuator_abs": "Σ_j ∫|P_j| dt, per actuator",
                 "positive_work": "positive actuator work Σ_j ∫max(P_j, 0) dt",
                 "electrical": "the motors' electrical energy"}
#: The limits the paper's path can violate: violation name -> (its measured column, the option
#: holding the limit, "max" | "min", unit, words).
_PAPER_LIMITS = {
    "impact_friction": ("paper_friction_landing", "friction", "max", "", "friction needed by the landing foot at impact"),
    "stance_friction": ("paper_stance_friction", "friction", "max", "", "friction needed along the stance"),
    "clearance": ("paper_clearance", "clearance", "min", " m", "swing-foot clearance over mid-step"),
    "normal_force": ("paper_stance_normal_force", "min_normal_force", "min", " M g", "smallest normal force"),
    "delta2": ("paper_delta2", "delta2_max", "max", "", "δ²"),
}


def paper_infeasibility(table: pd.DataFrame, manifest: Mapping) -> str:
    """In words: at which radii the paper's own path breaks the limits, which limit, by how much."""
    options = options_of(manifest)
    if "paper_feasible" not in table or not len(table):
        return ""
    bad = table[~table["paper_feasible"].astype(bool)]
    if bad.empty:
        return "The paper's own path meets every limit at every radius."
    parts = []
    for _, row in bad.iterrows():
        items = []
        for name in str(row.get("paper_violations", "")).split(","):
            if name not in _PAPER_LIMITS:
                if name:
                    items.append(name)
                continue
            column, option, sense, unit, words = _PAPER_LIMITS[name]
            limit = getattr(options, option, None)
            value = row.get(column, math.nan)
            if limit is None or not math.isfinite(float(value)):
                items.append(words)
                continue
            items.append(f"{words} {float(value):.3g}{unit} against {'at most' if sense == 'max' else 'at least'} "
                         f"{float(limit):g}{unit}")
        parts.append(f"R = {row['radius']:g}: " + "; ".join(items))
    every = " at every radius" if len(bad) == len(table) else ""
    return f"The paper's own path is infeasible under these limits{every} — " + ". ".join(parts) + "."


def _friction_text(rows: pd.DataFrame) -> str:
    mu = float(rows["friction"].iloc[0]) if len(rows) else math.inf
    return "μ = ∞ (no limit)" if not math.isfinite(mu) else f"μ = {mu:g}"


@FIGURES.generic_figure(
    "optimize",
    title="Choosing the foot radius — cost against the steps it must walk",
    shows=("Per foot radius R: the cost of transport of the cheapest gait whose mean first passage time on "
           "random ground (normal landing heights of deviation σ_h) is at least the required number of "
           "steps, against that number (log axis): the front of cost against robustness "
           "(optimize.require; table optimize_front). Crosses: front points the Monte Carlo check does not "
           "confirm. The table below it is the decision: per requirement, the cheapest radius."),
)
def radius_fronts(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> Figure:
    front = tables.get("optimize_front", pd.DataFrame())
    fig = Figure(figsize=(6.4, 3.8), layout="constrained")
    ax = fig.subplots()
    if front.empty:
        ax.text(0.5, 0.5, "no front: the config sets no optimize.require", ha="center", va="center",
                transform=ax.transAxes)
        ax.set_axis_off()
        return fig
    radii = sorted(front["radius"].unique())
    for colour, r in zip(line_colours(len(radii)), radii):
        rows = front[(front["radius"] == r) & (front["status"] == "ok")].sort_values("required_mfpt")
        label = f"R = {r:g} m" + ("" if len(rows) else " (no gait meets any)")
        ax.plot(rows["required_mfpt"], rows["cost_of_transport"], "o-", color=colour, label=label)
        doubt = rows[rows["reason"].astype(str).str.contains("Monte Carlo interval")]
        ax.plot(doubt["required_mfpt"], doubt["cost_of_transport"], "x", color="k", markersize=8,
                label="Monte Carlo disagrees" if len(doubt) and r == radii[-1] else None)
    ax.set_xscale("log")
    measure = str(front["energy_measure"].dropna().iloc[0]) if front["energy_measure"].notna().any() else ""
    ax.set_xlabel(f"required mean first passage time, σ_h = {1e3 * float(front['height_std'].iloc[0]):g} mm [steps]")
    ax.set_ylabel(f"cost of transport ({measure}) [-]")
    ax.legend(loc="best")
    return fig


def decision_sentence(decision: pd.DataFrame, robot: str = "this kind") -> str:
    """The section's first sentence, from the decision table: the choice at the middle requirement,
    then where it changes."""
    rows = decision.sort_values("required_mfpt")
    if rows.empty:
        return ""
    sigma = 1e3 * float(rows["height_std"].iloc[0])
    if not np.isfinite(rows["radius"].to_numpy(float)).any():
        low, high = float(rows["required_mfpt"].min()), float(rows["required_mfpt"].max())
        span = f"{low:g} steps" if low == high else f"any requirement from {low:g} to {high:g} steps"
        return (f"For a robot of {robot}, no foot radius meets {span} on ground of σ = {sigma:g} mm "
                f"roughness: at no radius did the optimiser find a gait inside the limits that walks "
                f"{low:g} steps on average before it falls.")
    middle = rows.iloc[len(rows) // 2]

    def choice(row):
        if not math.isfinite(float(row["radius"])):
            return "no radius meets it"
        return f"R = {float(row['radius']):g} m (cost of transport {float(row['cost_of_transport']):.3g})"

    text = (f"For a robot of {robot} that must walk {float(middle['required_mfpt']):g} steps on average before "
            f"it falls on ground of σ = {sigma:g} mm roughness, choose {choice(middle)}")

    def radius(row):
        return float(row["radius"]) if math.isfinite(float(row["radius"])) else None

    others = [(float(r["required_mfpt"]), choice(r)) for _, r in rows.iterrows() if radius(r) != radius(middle)]
    below = [f"{n:g} steps: {c}" for n, c in others if n < float(middle["required_mfpt"])]
    above = [f"{n:g} steps: {c}" for n, c in others if n > float(middle["required_mfpt"])]
    if below or above:
        text += "; the choice changes " + "; ".join(
            ([f"below (at {', '.join(below)})"] if below else []) + ([f"above (at {', '.join(above)})"] if above else []))
    else:
        costs = rows["cost_of_transport"].to_numpy(float)
        text += (f", at every requirement from {float(rows['required_mfpt'].min()):g} to "
                 f"{float(rows['required_mfpt'].max()):g} steps (cost {value_span(np.nanmin(costs), np.nanmax(costs))})")
    return text + "."


@FIGURES.caption("optimize", generic=True)
def radius_fronts_finding(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> str:
    decision = tables.get("decision", pd.DataFrame())
    front = tables.get("optimize_front", pd.DataFrame())
    if decision.empty:
        return "No decision: the config sets no optimize.require."
    name = str(composed_robot(manifest).get("name") or "")
    if not name:  # no robot file: the paper's robot (Table 1) or the config's own values
        name = "the paper's robot" if is_paper_robot(manifest) else f"the robot of {manifest.get('name', '')}"
    text = [decision_sentence(decision, f"this kind ({name})")]
    if "status" in front.columns and (front["status"] == "not_converged").any():
        short = front[front["status"] == "not_converged"]
        text.append(f"This is not settled: at {len(short)} of {len(front)} front points the optimiser stopped at "
                    f"its iteration cap short of the limits (largest violation "
                    f"{value_span(short['max_violation'].min(), short['max_violation'].max())}), so a radius "
                    "missing there has not been shown to fail.")
    if {"status", "converged"} <= set(front.columns):
        met = front[front["status"] == "ok"]
        open_ = met[~met["converged"].astype(bool)]
        if len(open_):
            text.append(f"At {len(open_)} of {len(met)} met front points the optimiser's trust region had not "
                        "converged when its iteration budget ran out (D491): each is a gait inside every limit, "
                        "so its cost is an upper bound on that radius's cheapest, and a radius that wins by a "
                        "few per cent may not win with a larger budget.")
    text.append("Per requirement, the cost of every radius: " + " | ".join(
        f"N = {float(r['required_mfpt']):g}: {r['costs']}" for _, r in decision.sort_values("required_mfpt").iterrows())
        + ".")
    if len(front):
        doubts = front[front["reason"].astype(str) != ""]
        if len(doubts):
            text.append(f"{len(doubts)} of {len(front)} front points carry a note: " + "; ".join(
                f"R = {r['radius']:g}, N = {r['required_mfpt']:g}: {str(r['reason'])[:160]}" for _, r in doubts.iterrows())
                + ".")
    return " ".join(text)


@FIGURES.generic_figure(
    "optimize",
    title="Choosing the foot radius — the decision",
    shows=("Table decision: per required MFPT and roughness, the cheapest radius whose gait meets the "
           "requirement (by the surrogate chain the optimiser constrains, not contradicted by Monte Carlo), "
           "its cost of transport and MFPT, the runner-up and every radius's cost."),
)
def radius_decision_table(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> pd.DataFrame:
    decision = tables.get("decision", pd.DataFrame())
    return decision.sort_values("required_mfpt") if len(decision) else pd.DataFrame({"decision": ["none"]})


@FIGURES.generic_figure(
    "optimize",
    title="Choosing the foot radius — the paper's path against the optimised path",
    shows=("Per foot radius R: (a) cost of transport (log scale), (b) δ², (c) relative basin width "
           "(ξ_max − ξ_min)/ξ_c and, where the config computes it (optimize.mfpt), (d) the mean first "
           "passage time on random ground (Markov chain, log scale), for the paper's hand-picked path "
           "(open circles, dashed) and the path "
           "optimised under the limits (filled, solid). Shaded: the paper's "
           "'between a half and three quarters' of the leg length; dotted: McGeer's l/3; star: the "
           "radius recommended under the config's weights."),
)
def radius_choice(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> Figure:
    table = tables.get("optimize", pd.DataFrame()).sort_values("radius")
    ok = _optimum_rows(tables)
    leg = leg_length(manifest)
    labels = [("cost_of_transport", "(a) cost of transport [-]"), ("delta2", "(b) δ² [-]"),
              ("basin_width", "(c) basin width (ξ_max − ξ_min)/ξ_c [-]")]
    if "mfpt" in table and table["mfpt"].notna().any():
        sigma = 1e3 * float(table["height_std"].dropna().iloc[0])
        labels.append(("mfpt", f"(d) steps to a fall (MFPT), σ_h = {sigma:g} mm [steps]"))
    if len(labels) > 3:  # two rows of two: four titles do not fit in one row
        fig = Figure(figsize=(9.0, 5.6), layout="constrained")
        axes = fig.subplots(2, 2, sharex=True).ravel()
    else:
        fig = Figure(figsize=(9.0, 3.1), layout="constrained")
        axes = fig.subplots(1, 3, sharex=True)
    scores = tables.get("radius_scores", pd.DataFrame())
    recommended = scores[scores["recommended"].astype(bool)] if len(scores) else scores
    best = float(recommended["radius"].iloc[0]) if len(recommended) else None
    for k, (ax, (column, title)) in enumerate(zip(axes, labels)):
        ax.set_title(title, loc="left")
        if len(labels) <= 3 or k >= 2:  # two rows share the bottom row's axis label
            ax.set_xlabel("foot radius R [m]")
        ax.axvspan(PAPER_BAND[0] * leg, PAPER_BAND[1] * leg, color="0.92", zorder=0)
        ax.axvline(MCGEER_FRACTION * leg, color="0.4", linestyle=":", linewidth=0.9)
        paper = table[["radius", f"paper_{column}"]].dropna()
        ax.plot(paper["radius"], paper[f"paper_{column}"], "o--", mfc="white", color="#2166ac",
                label="paper's path")
        ax.plot(ok["radius"], ok[column], "o-", color="#b2182b", label="optimised path")
        if best is not None:
            ax.plot([best], ok.loc[ok["radius"] == best, column], "*", color="#b2182b", markersize=11)
        failed = table[table["status"] != "ok"]
        for r in failed["radius"]:
            ax.axvline(r, color="#b2182b", alpha=0.3, linewidth=4)
    axes[0].set_yscale("log")
    if len(labels) > 3:
        axes[3].set_yscale("log")
    axes[0].set_ylabel("[-]")
    axes[0].legend(loc="best")
    fig.suptitle(f"{_friction_text(table)}; shaded: R in [l/2, 3l/4], dotted: l/3 (l = {leg:g} m)",
                 fontsize=8.5)
    return fig


@FIGURES.caption("optimize", generic=True)
def radius_choice_finding(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> str:
    table = tables.get("optimize", pd.DataFrame()).sort_values("radius")
    ok = _optimum_rows(tables)
    if ok.empty:
        return "No radius has a feasible optimised gait."
    pairs = ", ".join(f"R = {r:g}: {p:.3g} → {o:.3g}" for r, p, o in
                      zip(ok["radius"], ok["paper_cost_of_transport"], ok["cost_of_transport"]))
    measure = str(ok["energy_measure"].iloc[0]) if "energy_measure" in ok else "total_power"
    text = [f"{_friction_text(table)}. Cost of transport ({MEASURE_WORDS.get(measure, measure)}), paper's path → "
            f"optimised: {pairs}."]
    if "cot_total_power" in ok and measure != "total_power":
        text.append("By the paper's measure (eq. 61, |Σ P_j|, which lets one motor's negative work pay for another's "
                    "positive work): " + ", ".join(f"R = {r:g}: {p:.3g} → {o:.3g}" for r, p, o in
                                                    zip(ok["radius"], ok["paper_cot_total_power"], ok["cot_total_power"]))
                    + "; per actuator (Σ_j ∫|P_j|): " + ", ".join(
                        f"R = {r:g}: {p:.3g} → {o:.3g}" for r, p, o in
                        zip(ok["radius"], ok["paper_cot_actuator_abs"], ok["cot_actuator_abs"])) + ".")
    failed = table[table["status"] != "ok"]
    if len(failed):
        text.append("No feasible optimum at R = " + ", ".join(f"{r:g}" for r in failed["radius"])
                    + f" ({'; '.join(sorted(set(failed['reason'].astype(str))))[:200]}).")
    text.append(paper_infeasibility(table, manifest))
    checked = int(ok["sim_checked"].sum())
    text.append(f"{checked} of {len(ok)} optima pass the 20-step full-order check (simulation vs map to 1e-6, "
                "friction, normal force and clearance at every sample).")
    paper_trend = np.sign(np.diff(table["paper_cost_of_transport"].dropna().to_numpy()))
    opt_trend = np.sign(np.diff(ok["cost_of_transport"].to_numpy()))
    if len(paper_trend) and len(opt_trend):
        text.append("The paper's path gets cheaper as R grows" if np.all(paper_trend < 0) else
                    "The paper's path's cost does not fall monotonically with R")
        text[-1] += ("; so does the optimised path." if np.all(opt_trend < 0) else
                     "; the optimised path's does not fall monotonically: part of the paper's trade-off "
                     "was the path's.")
    if "mfpt" in ok and ok["mfpt"].notna().any():
        sigma = 1e3 * float(ok["height_std"].dropna().iloc[0])
        text.append(f"Mean first passage time on random ground (σ_h = {sigma:g} mm, Markov chain), paper's path "
                    "→ optimised: " + ", ".join(f"R = {r:g}: {p:.3g} → {o:.3g}" for r, p, o in
                                                zip(ok["radius"], ok["paper_mfpt"], ok["mfpt"])) + " steps.")
        ratio = (ok["paper_mfpt"] / ok["mfpt"]).to_numpy(float)
        if np.all(ratio > 1):
            text.append(f"At every radius the optimised path falls sooner than the paper's (the paper's path walks "
                        f"{value_span(np.min(ratio), np.max(ratio))} times as many steps): what it saves in energy it "
                        "pays in robustness.")
    scores = tables.get("radius_scores", pd.DataFrame())
    if len(scores):
        best = scores[scores["recommended"].astype(bool)]
        text.append(f"Weighted score (an option, weights {scores['weights'].iloc[0]} nobody chose, each criterion "
                    f"normalised over the radii swept: {scores['criteria'].iloc[0]}; 0 is best): "
                    + ", ".join(f"R = {r:g}: {v:.2f}" for r, v in zip(scores["radius"], scores["score"]))
                    + (f"; lowest at R = {float(best['radius'].iloc[0]):g} m" if len(best) else "")
                    + "; Pareto-optimal: " + ", ".join(f"{r:g}" for r in scores.loc[scores["pareto"].astype(bool), "radius"])
                    + " m. The decision above does not use it.")
    return " ".join(text)


@FIGURES.generic_figure(
    "optimize",
    title="Choosing the foot radius — the reference paths",
    shows=("h_d(θ3) over the step at each radius: interlink angle, torso angle, stance and swing leg "
           "lengths, and the swing foot's height; dashed: the paper's path, solid: the optimised one."),
)
def radius_choice_paths(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> Figure:
    paths = tables.get("optimize_path", pd.DataFrame())
    fig = Figure(figsize=(9.0, 5.0), layout="constrained")
    axes = fig.subplots(2, 3, sharex=True).ravel()
    quantities = [("h1", "interlink angle h1 [rad]"), ("torso", "torso angle [rad]"),
                  ("l1", "stance leg l1 [m]"), ("l2", "swing leg l2 [m]"),
                  ("swing_height", "swing-foot height [m]")]
    radii = sorted(paths["radius"].unique()) if len(paths) else []
    colours = line_colours(len(radii))
    for ax, (column, label) in zip(axes, quantities):
        ax.set_title(label, loc="left")
        for colour, r in zip(colours, radii):
            for kind, style in (("paper", "--"), ("optimum", "-")):
                rows = paths[(paths["radius"] == r) & (paths["path"] == kind)]
                if len(rows):
                    ax.plot(rows["th3"], rows[column], style, color=colour,
                            label=f"R = {r:g} m" if kind == "optimum" else None)
    for ax in axes[3:5]:
        ax.set_xlabel("θ3 [rad]")
    axes[2].set_xlabel("θ3 [rad]")
    axes[5].axis("off")
    handles, labels = axes[0].get_legend_handles_labels()
    from matplotlib.lines import Line2D
    handles += [Line2D([], [], color="0.3", linestyle="--", label="paper's path"),
                Line2D([], [], color="0.3", linestyle="-", label="optimised path")]
    axes[5].legend(handles=handles, loc="center")
    return fig


@FIGURES.generic_figure(
    "optimize",
    title="Choosing the foot radius — per-actuator work, the paper's path beside the optimum",
    shows=("Per radius, the positive and the negative work [J] over one cyclic step of each actuator "
           "(stance knee, swing knee, stance hip, swing hip), for the paper's path and the optimum (table "
           "optimize: work_positive_<joint>, work_negative_<joint>), and each measure's cost of transport."),
)
def per_actuator_work(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> pd.DataFrame:
    table = tables.get("optimize", pd.DataFrame()).sort_values("radius")
    joints = (("knee1", "stance knee"), ("knee2", "swing knee"), ("hip1", "stance hip"), ("hip2", "swing hip"))
    rows = []
    for _, row in table.iterrows():
        for prefix, label in (("paper_", "paper's path"), ("", "optimum")):
            if f"{prefix}work_positive_knee1" not in row or not math.isfinite(float(row[f"{prefix}work_positive_knee1"])):
                continue
            out = {"R [m]": row["radius"], "path": label}
            for joint, words in joints:
                out[f"{words} + [J]"] = round(float(row[f"{prefix}work_positive_{joint}"]), 3)
                out[f"{words} − [J]"] = round(float(row[f"{prefix}work_negative_{joint}"]), 3)
            for column, words in (("cot_total_power", "CoT eq. 61"), ("cot_actuator_abs", "CoT Σ|P_j|"),
                                  ("cot_positive_work", "CoT positive"), ("cot_electrical", "CoT electrical")):
                out[words] = round(float(row.get(prefix + column, math.nan)), 4)
            rows.append(out)
    return pd.DataFrame(rows)
