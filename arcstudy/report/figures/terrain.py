"""The terrain study's figures (walking on random ground): MFPT, survival curves, failure modes.

Generic figures of the ``terrain`` study (any result directory of that kind without a ``control:``
section gets them; ``configs/beyond-paper/rough-ground-terrain.yaml`` makes the report's section). Each
caption computes its finding from the tables.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from ...studies.terrain.tables import FALLS
from ..plotting import line_colours, no_data, radius_colour, radius_norm
from ..registry import FigureSet
from ..tables import ok_rows

FIGURES = FigureSet("terrain")

#: Colours of the falls (``FALLS``, in the order the failure-mode bars stack them).
FALL_COLOURS = ("#4575b4", "#d73027", "#f46d43", "#fdae61", "#1a9850", "#66bd63", "#35978f", "#bf812d", "#762a83",
                "#8c510a", "0.6")
FALL_MARKERS = {"ok": "*", "rocked_back": "v", "lift_off": "^", "fell_forward": ">", "slip": "s", "trip": "D",
                "scuff": "d", "dig": "h", "off_edge": "p", "no_touchdown": "X", "impact_inadmissible": "P"}
assert len(FALL_COLOURS) == len(FALLS)


def radius_label(radius: float) -> str:
    return f"R = {radius:.2g} m"


# --- terrain --------------------------------------------------------------------------------------

def _terrain(tables, name: str = "terrain") -> pd.DataFrame:
    """The table's ok rows without a push (with a push_std list, the smallest push's rows: the
    figures of the roughness; ``terrain_pushes`` draws the pushes)."""
    table = tables.get(name)
    if table is None or table.empty:
        return pd.DataFrame()
    table = ok_rows(table)
    if "push_std" in table and table["push_std"].notna().any():
        table = table[table["push_std"] == table["push_std"].min()]
    return table.sort_values(["height_std", "radius"] if "radius" in table else ["height_std"])


@FIGURES.generic_figure(
    "terrain",
    title="Walking on rough ground — mean first passage time against the foot radius",
    shows=("(a) Expected steps before a fall (MFPT, log axis) against R, one colour per roughness "
           "(standard deviation of the landing heights): Monte Carlo MLE with its 95 % interval (dots "
           "and bars; censored walks included), the Markov chain of the meshed step map (dashed, open "
           "squares). A triangle at the top marks no fall at all (the Monte Carlo lower bound). "
           "(b) How the walks fell at each R, at the largest roughness. (c), with a list of push_std: the "
           "MFPT against the standard deviation of a horizontal push at the hip at each step's start, one "
           "colour per R, at the smallest roughness."),
)
def terrain_mfpt(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> Figure:
    table = _terrain(tables)
    full = ok_rows(tables["terrain"]) if "terrain" in tables and not tables["terrain"].empty else pd.DataFrame()
    pushes = "push_std" in full and full["push_std"].nunique() > 1
    fig = Figure(figsize=(8.6 if not pushes else 12.5, 3.5), layout="constrained")
    if pushes:
        ax, bar_ax, push_ax = fig.subplots(1, 3, width_ratios=(1.5, 1.0, 1.2))
        _push_panel(push_ax, full)
    else:
        ax, bar_ax = fig.subplots(1, 2, width_ratios=(1.5, 1.0))
    ax.set_xlabel(r"foot radius $R$ [m]")
    ax.set_ylabel("MFPT [steps]")
    bar_ax.set_xlabel(r"foot radius $R$ [m]")
    bar_ax.set_ylabel("walks [-]")
    if table.empty:
        no_data(ax)
        no_data(bar_ax)
        return fig
    ax.set_yscale("log")
    stds = sorted(table["height_std"].unique())
    colours = line_colours(len(stds))
    values = np.concatenate([table[k].to_numpy(float) for k in ("mfpt_mc", "mfpt_mc_low", "mfpt_markov")])
    values = values[np.isfinite(values)]
    ceiling = 10 ** math.ceil(math.log10(max(values.max() if values.size else 10.0, 10.0)) + 0.2)
    offsets = np.linspace(-0.008, 0.008, len(stds)) if len(stds) > 1 else [0.0]
    handles = []
    for colour, std, dx in zip(colours, stds, offsets):
        rows = table[table["height_std"] == std].sort_values("radius")
        r = rows["radius"].to_numpy(float) + dx
        mc, low, high = (rows[k].to_numpy(float) for k in ("mfpt_mc", "mfpt_mc_low", "mfpt_mc_high"))
        fell = np.isfinite(mc)
        if fell.any():
            ax.errorbar(r[fell], mc[fell], yerr=[mc[fell] - low[fell], np.minimum(high[fell], ceiling) - mc[fell]],
                        fmt="o", color=colour, capsize=2.5, zorder=3)
        if (~fell).any():  # no fall: only the lower end of the interval exists
            ax.plot(r[~fell], low[~fell], linestyle="none", marker="^", color=colour, markersize=6, zorder=3)
        markov = rows["mfpt_markov"].to_numpy(float)
        shown = np.isfinite(markov)
        if shown.any():
            ax.plot(r[shown], markov[shown], linestyle="--", marker="s", markerfacecolor="none", color=colour,
                    zorder=2)
        handles.append(Line2D([], [], color=colour, linewidth=4, label=f"σ = {1000 * std:.3g} mm"))
    handles += [Line2D([], [], color="0.3", marker="o", linestyle="none", label="Monte Carlo, 95 % interval"),
                Line2D([], [], color="0.3", marker="s", markerfacecolor="none", linestyle="--", label="Markov chain"),
                Line2D([], [], color="0.3", marker="^", linestyle="none", label="no fall: MFPT above this")]
    ax.set_ylim(top=ceiling)
    worst = table[table["height_std"] == stds[-1]].sort_values("radius")
    bottom = np.zeros(len(worst))
    width = 0.6 * _spacing(worst["radius"])
    for fall, colour in zip(FALLS, FALL_COLOURS):
        counts = worst[f"falls_{fall}"].to_numpy(float) if f"falls_{fall}" in worst else np.zeros(len(worst))
        if counts.any():
            bar_ax.bar(worst["radius"], counts, bottom=bottom, width=width, color=colour, label=fall.replace("_", " "))
        bottom += counts
    censored = worst["runs"].to_numpy(float) - bottom
    bar_ax.bar(worst["radius"], censored, bottom=bottom, width=width, color="none", edgecolor="0.5", hatch="//",
               label="no fall (censored)")
    bar_ax.set_title(f"(b) how the walks ended, σ = {1000 * stds[-1]:.3g} mm", loc="left")
    ax.set_title("(a) MFPT, Monte Carlo and Markov chain", loc="left")
    fig.legend(handles=handles + bar_ax.get_legend_handles_labels()[0], loc="outside right upper", fontsize=7)
    return fig


def _push_panel(ax, full: pd.DataFrame) -> None:
    """Panel (c): MFPT (Monte Carlo with its interval, chain dashed) against push_std, per radius."""
    std = float(full["height_std"].min())
    rows_all = full[full["height_std"] == std]
    ax.set_xlabel("push_std [N s]")
    ax.set_ylabel("MFPT [steps]")
    ax.set_yscale("log")
    norm = radius_norm(rows_all["radius"].unique())
    finite = rows_all[["mfpt_mc", "mfpt_mc_low", "mfpt_markov"]].to_numpy(float)
    finite = finite[np.isfinite(finite)]
    ceiling = 10 ** math.ceil(math.log10(max(finite.max() if finite.size else 10.0, 10.0)) + 0.2)
    for radius, rows in rows_all.groupby("radius"):
        rows = rows.sort_values("push_std")
        colour = radius_colour(norm, radius)
        p = rows["push_std"].to_numpy(float)
        mc, low, high = (rows[k].to_numpy(float) for k in ("mfpt_mc", "mfpt_mc_low", "mfpt_mc_high"))
        fell = np.isfinite(mc)
        if fell.any():
            ax.errorbar(p[fell], mc[fell], yerr=[mc[fell] - low[fell], np.minimum(high[fell], ceiling) - mc[fell]],
                        fmt="o-", color=colour, capsize=2.5, label=radius_label(radius))
        if (~fell).any():
            ax.plot(p[~fell], low[~fell], linestyle="none", marker="^", color=colour)
        markov = rows["mfpt_markov"].to_numpy(float)
        if np.isfinite(markov).any():
            ax.plot(p, markov, linestyle="--", marker="s", markerfacecolor="none", color=colour)
    ax.set_ylim(top=ceiling)
    ax.set_title(f"(c) pushed, σ = {1000 * std:.3g} mm", loc="right")
    ax.legend(fontsize=7, loc="lower left")


def push_sentences(tables) -> list[str]:
    """What the terrain table says about its disturbances beyond the ground, for the caption."""
    table = tables.get("terrain")
    if table is None or table.empty or "push_std" not in table:
        return []
    table = ok_rows(table)
    sentences = []
    if table["push_std"].nunique() > 1:
        monotone, chain_monotone, settings = 0, 0, 0
        for _, rows in table.groupby(["radius", "height_std"]):
            rows = rows.sort_values("push_std")
            settings += 1
            monotone += bool(np.all(np.diff(rows["mfpt_mc"].replace(np.inf, 1e300).to_numpy()) <= 0))
            chain = rows["mfpt_markov"].replace(np.inf, 1e300).to_numpy(float)
            chain_monotone += bool(np.all(np.isfinite(chain)) and np.all(np.diff(chain) <= 0))
        sentences.append(f"The MFPT falls with push_std (a horizontal impulse at the hip at each step's start) in "
                         f"{monotone} of {settings} (radius, roughness) settings by Monte Carlo and in {chain_monotone} "
                         "by the chain.")
        pushed = agreement(table[table["push_std"] > 0])
        if len(pushed):
            off = pushed[~pushed["agrees"]]
            sentences.append(f"With pushes the chain agrees with the Monte Carlo (within its interval widened by 25 %) at "
                             f"{int(pushed['agrees'].sum())} of {len(pushed)} settings with an MFPT of 20-2000 steps"
                             + (": not at " + ", ".join(f"R = {r:.2g} m, {p:g} N s (chain {c:.3g}, Monte Carlo {m:.3g})"
                                                        for r, p, c, m in zip(off["radius"], off["push_std"],
                                                                              off["mfpt_markov"], off["mfpt_mc"]))
                                if len(off) else "") + ".")
    notes = sorted(set(n for n in table.get("markov_note", pd.Series(dtype=str)).fillna("") if n))
    if notes:
        sentences.append("No chain for some rows: " + "; ".join(notes) + ".")
    others = [f"{name} {table[name].max():.3g}" for name in ("mass_std", "sensor_std") if name in table
              and table[name].max() > 0]
    if "torque_limit" in table and (table["torque_limit"].fillna("") != "").any():
        others.append(f"torques saturated at {table['torque_limit'].iloc[0]}")
    if others:
        sentences.append("The walks also carry " + ", ".join(others) + " (docs/config.md, terrain).")
    return sentences


def _spacing(values) -> float:
    values = np.unique(np.asarray(values, float))
    return float(np.min(np.diff(values))) if len(values) > 1 else 0.2


def agreement(table: pd.DataFrame, widen: float = 0.25, low: float = 20.0, high: float = 2000.0) -> pd.DataFrame:
    """Rows with a finite MC MFPT in [low, high]; ``agrees`` when the chain's MFPT lies in the MC
    interval widened by ``widen`` (each end moved away from the estimate by that share)."""
    rows = table[np.isfinite(table["mfpt_mc"]) & (table["mfpt_mc"] >= low) & (table["mfpt_mc"] <= high)].copy()
    lo = rows["mfpt_mc"] - (1 + widen) * (rows["mfpt_mc"] - rows["mfpt_mc_low"])
    hi = rows["mfpt_mc"] + (1 + widen) * (rows["mfpt_mc_high"] - rows["mfpt_mc"])
    rows["agrees"] = (rows["mfpt_markov"] >= lo) & (rows["mfpt_markov"] <= hi)
    return rows


@FIGURES.caption("terrain", generic=True)
def terrain_finding(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> str:
    table = _terrain(tables)
    if table.empty:
        return "No valid points."
    sentences = []
    flat = table[table["height_std"] == 0]
    if len(flat):
        walks = int(flat["runs"].sum())
        falls = int(flat["falls"].sum())
        sentences.append(f"On level ground {falls} of {walks} walks fell within {int(flat['max_steps'].max())} steps.")
    for std in sorted(table["height_std"].unique()):
        if std == 0:
            continue
        rows = table[table["height_std"] == std].sort_values("radius")
        key = rows["mfpt_mc"].replace(np.inf, 1e300)
        best = rows.loc[key.idxmax()]
        worst = rows.loc[key.idxmin()]
        tied = rows[(rows.index != best.name) & (rows["mfpt_mc_high"] >= best["mfpt_mc_low"])]["radius"]
        text = "no fall" if not np.isfinite(best["mfpt_mc"]) else f"MFPT {best['mfpt_mc']:.3g} steps"
        tie = (f", its interval overlapping that of R = {', '.join(f'{r:.2g}' for r in tied)} m" if len(tied) else "")
        sentences.append(
            f"At σ = {1000 * std:.3g} mm the radius that walks longest is R = {best['radius']:.2g} m ({text}{tie}); "
            f"the shortest is R = {worst['radius']:.2g} m (MFPT {worst['mfpt_mc']:.3g}).")
    roughest = table[table["height_std"] == table["height_std"].max()].sort_values("radius")
    basin = (roughest["xi_c"] - roughest["xi_min"]) / roughest["xi_c"]
    order = np.argsort(roughest["radius"].to_numpy())
    grazes = roughest["falls_scuff"] if "falls_scuff" in roughest else 0 * roughest["falls"]
    parts = [f"R = {r:.2g} m: δ² {d:.3f}, basin {w:.2f}, MFPT {m:.3g}, {100 * t / max(f, 1):.0f} % of falls trips, "
             f"{100 * c / max(f, 1):.0f} % scuffs"
             for r, d, w, m, t, c, f in zip(roughest["radius"].to_numpy()[order], roughest["delta2"].to_numpy()[order],
                                            basin.to_numpy()[order], roughest["mfpt_mc"].to_numpy()[order],
                                            roughest["falls_trip"].to_numpy()[order], grazes.to_numpy()[order],
                                            roughest["falls"].to_numpy()[order])]
    mfpt = roughest["mfpt_mc"].replace(np.inf, 1e300).to_numpy()
    by_basin = np.argsort(basin.to_numpy())
    grows = bool(np.all(np.diff(mfpt[by_basin]) >= 0))
    slowest = roughest.loc[roughest["delta2"].idxmax()]
    best = roughest.loc[roughest["mfpt_mc"].replace(np.inf, 1e300).idxmax()]
    costs = "costs no steps (its MFPT is the longest or within the longest's interval)" \
        if slowest["mfpt_mc_high"] >= best["mfpt_mc_low"] else "shortens the walk"
    sentences.append("At the roughest ground (" + "; ".join(parts) + "; basin = (xi_c - xi_min)/xi_c) the MFPT "
                     + ("grows" if grows else "does not grow monotonically") + " with the basin width, "
                     f"and the slowest convergence (δ² = {slowest['delta2']:.3f} at R = {slowest['radius']:.2g} m) {costs}.")
    monotone = []
    for _radius, rows in table.groupby("radius"):
        values = rows.sort_values("height_std")["mfpt_mc"].replace(np.inf, 1e300).to_numpy()
        monotone.append(bool(np.all(np.diff(values) <= 0)))
    sentences.append(f"The Monte Carlo MFPT falls with the roughness at {sum(monotone)} of {len(monotone)} radii.")
    agree = agreement(table)
    if len(agree):
        sentences.append(f"Markov chain and Monte Carlo agree (chain within the MC 95 % interval widened by 25 %) "
                         f"at {int(agree['agrees'].sum())} of the {len(agree)} settings with an MFPT of 20-2000 steps.")
    sentences += push_sentences(tables)
    return " ".join(sentences)


@FIGURES.generic_figure(
    "terrain",
    title="Walking on rough ground — survival curves",
    shows=("P(no fall in the first k steps) against k for each foot radius at the roughest ground that "
           "lets some walks fall: Kaplan-Meier estimate of the Monte Carlo walks (solid) and the Markov "
           "chain's (dashed)."),
)
def terrain_survival(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> Figure:
    table = _terrain(tables, "terrain_survival")
    fig = Figure(figsize=(6.4, 3.3), layout="constrained")
    ax = fig.subplots()
    ax.set_xlabel("step k [-]")
    ax.set_ylabel("P(no fall in the first k steps) [-]")
    if table.empty:
        no_data(ax)
        return fig
    falling = table.groupby("height_std")["survival_mc"].min()
    falling = falling[falling < 1.0]
    std = float(falling.index.max()) if len(falling) else float(table["height_std"].max())
    rows = table[table["height_std"] == std]
    norm = radius_norm(rows["radius"].unique())
    for radius, curve in rows.groupby("radius"):
        curve = curve.sort_values("step")
        colour = radius_colour(norm, radius)
        ax.plot(curve["step"], curve["survival_mc"], color=colour, label=radius_label(radius), drawstyle="steps-post")
        if curve["survival_markov"].notna().any():
            ax.plot(curve["step"], curve["survival_markov"], color=colour, linestyle="--", linewidth=1.0)
    ax.set_ylim(-0.02, 1.02)
    ax.set_title(f"σ = {1000 * std:.3g} mm", loc="left")
    handles = ax.get_legend_handles_labels()[0] + [
        Line2D([], [], color="0.3", label="Monte Carlo"), Line2D([], [], color="0.3", linestyle="--", label="Markov chain")]
    fig.legend(handles=handles, loc="outside right upper")
    return fig
