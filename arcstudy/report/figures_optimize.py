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

from ..model.params import RobotParams
from .findings import value_span
from .plotting import line_colours
from .registry import caption, generic_figure

#: McGeer's radius for a passive walker: a third of the leg length [-, times l].
MCGEER_FRACTION = 1.0 / 3.0
#: The paper's recommendation (§6.5): between a half and three quarters of the leg length.
PAPER_BAND = (0.5, 0.75)
#: The criteria of the decision: column, better when ("low" | "high"), label. The fourth, the
#: MFPT on the config's roughness (``optimize.mfpt``), counts only where every row has it, and on
#: a log scale (it spans decades: ten times longer counts the same anywhere, D106).
CRITERIA = (("cost_of_transport", "low", "cost of transport"),
            ("delta2", "low", "δ²"),
            ("basin_width", "high", "basin width"),
            ("mfpt", "high", "MFPT"))


def _optimum_rows(tables: Mapping[str, pd.DataFrame]) -> pd.DataFrame:
    table = tables.get("optimize")
    if table is None or table.empty:
        return pd.DataFrame()
    return table[table["status"] == "ok"].sort_values("radius")


def _config(manifest: Mapping) -> dict:
    config = manifest.get("config") or {}
    return config if isinstance(config, dict) else {}


def _leg(manifest: Mapping) -> float:
    robot = _config(manifest).get("robot") or {}
    default = RobotParams().leg_length  # a config that states none has the default robot's
    return float(robot.get("leg_length", default)) if isinstance(robot, dict) else default


def _weights(manifest: Mapping) -> tuple:
    options = _config(manifest).get("optimize") or {}
    weights = options.get("weights") if isinstance(options, dict) else None
    return tuple(float(w) for w in weights) if weights else (1.0, 1.0, 1.0)


def decision_weights(manifest: Mapping) -> tuple:
    """The config's weights of the criteria: ``optimize.weights`` (three), then ``optimize.mfpt.weight``
    (default 1) when the config computes the MFPT."""
    options = _config(manifest).get("optimize") or {}
    mfpt = options.get("mfpt") if isinstance(options, dict) else None
    if not isinstance(mfpt, dict):
        return _weights(manifest)
    return _weights(manifest) + (float(mfpt.get("weight", 1.0)),)


def _has_mfpt(rows: pd.DataFrame) -> bool:
    return len(rows) > 0 and "mfpt" in rows and bool(np.all(np.isfinite(rows["mfpt"].to_numpy(float))))


def criteria_of(rows: pd.DataFrame, weights=None) -> tuple:
    """The criteria ``rows`` are judged on: the first three, and the MFPT when every row has one
    and ``weights`` (if given) has a fourth entry."""
    use_mfpt = _has_mfpt(rows) and (weights is None or len(weights) > 3)
    return CRITERIA if use_mfpt else CRITERIA[:3]


#: Values of a criterion within this relative difference are ties (an optimum's delta2 sits on
#: its bound at every radius, to the solver's tolerance).
TIE = 1e-3


def _criteria(rows: pd.DataFrame, criteria=CRITERIA[:3]) -> np.ndarray:
    """Criteria as columns to minimise, rounded to ties (the MFPT as log10)."""
    out = []
    for column, sense, _ in criteria:
        v = rows[column].to_numpy(float)
        v = (np.log10(v) if column == "mfpt" else v) * (1.0 if sense == "low" else -1.0)
        scale = TIE * max(float(np.nanmax(np.abs(v))), 1e-300)
        out.append(np.round(v / scale) * scale)
    return np.column_stack(out)


def pareto_radii(rows: pd.DataFrame, weights=None) -> list:
    """Radii no other radius beats on every criterion (lower CoT, lower δ², wider basin, and a
    longer MFPT where ``criteria_of(rows, weights)`` has it) [m]; differences below TIE are ties."""
    values = _criteria(rows, criteria_of(rows, weights))
    keep = []
    for i in range(len(rows)):
        dominated = any(np.all(values[j] <= values[i]) and np.any(values[j] < values[i])
                        for j in range(len(rows)) if j != i)
        if not dominated:
            keep.append(float(rows["radius"].iloc[i]))
    return keep


def recommend_radius(rows: pd.DataFrame, weights=(1.0, 1.0, 1.0)) -> tuple[float, pd.Series]:
    """Radius with the lowest weighted score; each criterion normalised to [0, 1] over the radii
    (0 = the best radius on it; ties within TIE count as equal). Four weights add the MFPT (log10)
    when every row has it. Returns (radius [m], score per radius)."""
    score = np.zeros(len(rows))
    for w, v in zip(weights, _criteria(rows, criteria_of(rows, weights)).T):
        span = np.nanmax(v) - np.nanmin(v)
        score += w * ((v - np.nanmin(v)) / span if span > 0 else np.zeros_like(v))
    scores = pd.Series(score, index=rows["radius"].to_numpy(float))
    return float(scores.idxmin()), scores


def _friction_text(rows: pd.DataFrame) -> str:
    mu = float(rows["friction"].iloc[0]) if len(rows) else math.inf
    return "μ = ∞ (no limit)" if not math.isfinite(mu) else f"μ = {mu:g}"


@generic_figure(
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
    leg = _leg(manifest)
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
    best = recommend_radius(ok, decision_weights(manifest))[0] if len(ok) >= 2 else None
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


@caption("optimize", generic=True)
def radius_choice_finding(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> str:
    table = tables.get("optimize", pd.DataFrame()).sort_values("radius")
    ok = _optimum_rows(tables)
    if ok.empty:
        return "No radius has a feasible optimised gait."
    leg = _leg(manifest)
    pairs = ", ".join(f"R = {r:g}: {p:.3g} → {o:.3g}" for r, p, o in
                      zip(ok["radius"], ok["paper_cost_of_transport"], ok["cost_of_transport"]))
    text = [f"{_friction_text(table)}. Cost of transport, paper's path → optimised: {pairs}."]
    failed = table[table["status"] != "ok"]
    if len(failed):
        text.append("No feasible optimum at R = " + ", ".join(f"{r:g}" for r in failed["radius"])
                    + f" ({'; '.join(sorted(set(failed['reason'].astype(str))))[:200]}).")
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
    if len(ok) >= 2:
        weights = decision_weights(manifest)
        criteria = criteria_of(ok, weights)
        front = pareto_radii(ok, weights)
        best, _ = recommend_radius(ok, weights)
        text.append(f"Pareto-optimal radii ({', '.join(c[2] for c in criteria)}): "
                    + ", ".join(f"{r:g}" for r in front) + " m.")
        text.append(f"Recommended under weights {tuple(weights)}: R = {best:g} m = {best / leg:.2f} l "
                    f"(McGeer: l/3 = {leg / 3:.3g} m; the paper: {PAPER_BAND[0] * leg:g}–{PAPER_BAND[1] * leg:g} m).")
        if len(criteria) > 3:
            without, _ = recommend_radius(ok, weights[:3])
            text.append(f"Without the MFPT: R = {without:g} m = {without / leg:.2f} l"
                        + (" — the MFPT moves the choice." if without != best else " — the same."))
    return " ".join(text)


@generic_figure(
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
