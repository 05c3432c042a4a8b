"""The report's section "Does the foot still matter under feedback?" (issue 21).

One terrain study (``configs/beyond-paper/feedback-foot-radius.yaml``) compares, on the same random
ground, the fixed path, the re-timed path, event feedback (proprioceptive and preview) and a gait
library (proprioceptive and preview), per foot radius and roughness: each MFPT by the Markov chain
with its Monte Carlo estimate and 95 % interval beside it, and the walks' energy in the energy
study's measures (positive work, per actuator, electrical).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from ..plotting import no_data
from ..manifest import options_of
from ..registry import FigureSet
from ..tables import ok_rows


def has_control(manifest: Mapping) -> bool:
    """A terrain folder whose config has a ``control:`` section: the controllers compared."""
    return bool(getattr(options_of(manifest), "control", None))


FIGURES = FigureSet("terrain", applies=has_control)


#: Controllers in the order shown, with their labels and colours.
CONTROLLERS = (
    (("fixed", "none"), "fixed path", "0.2"),
    (("renormalised", "none"), "re-timed path", "#1f78b4"),
    (("event", "proprioceptive"), "event feedback", "#33a02c"),
    (("event", "preview"), "event feedback + preview", "#b2df8a"),
    (("library", "proprioceptive"), "gait library", "#e31a1c"),
    (("library", "preview"), "gait library + preview", "#fb9a99"),
)


def feedback_table(tables: Mapping[str, pd.DataFrame]) -> pd.DataFrame:
    """The terrain rows with roughness > 0, one per (radius, roughness, controller, information)."""
    table = tables.get("terrain")
    if table is None or table.empty or "controller" not in table:
        return pd.DataFrame()
    table = ok_rows(table)
    table = table[table["height_std"] > 0]
    return table.drop_duplicates(["radius", "height_std", "controller", "information"]).copy()


def _label(controller: str, information: str) -> str:
    for key, label, _ in CONTROLLERS:
        if key == (controller, information):
            return label
    return f"{controller} ({information})"


@FIGURES.generic_figure(
    "terrain",
    title="Does the foot still matter under feedback? — MFPT against the foot radius",
    shows=("Mean first passage time (expected steps to a fall) against the foot radius R, one panel per "
           "roughness σ, one colour per controller: the Markov chain's MFPT (line) and the Monte Carlo "
           "estimate with its 95 % interval (marker and bar) on the same random ground."),
)
def feedback_mfpt(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> Figure:
    table = feedback_table(tables)
    stds = sorted(table["height_std"].unique()) if len(table) else []
    fig = Figure(figsize=(4.0 * max(1, len(stds)) + 1.6, 3.6), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, max(1, len(stds)), sharey=True))
    if not stds:
        no_data(axes[0])
        return fig
    handles = []
    spacing = np.min(np.diff(np.unique(table["radius"]))) if table["radius"].nunique() > 1 else 0.2
    for ax, std in zip(axes, stds):
        rows = table[table["height_std"] == std]
        for n, (key, label, colour) in enumerate(CONTROLLERS):
            part = rows[(rows["controller"] == key[0]) & (rows["information"] == key[1])].sort_values("radius")
            if part.empty:
                continue
            shift = (n - 2.5) * 0.04 * spacing  # side by side, so the intervals stay readable
            x = part["radius"].to_numpy(float) + shift
            ax.plot(x, part["mfpt_markov"], color=colour, linewidth=1.4)
            mc = part["mfpt_mc"].to_numpy(float)
            finite = np.isfinite(mc)
            with np.errstate(invalid="ignore"):
                low = np.clip(mc - part["mfpt_mc_low"].to_numpy(float), 0, None)
                high = np.clip(part["mfpt_mc_high"].to_numpy(float) - mc, 0, None)
            high = np.where(np.isfinite(high), high, 10 * mc)
            ax.errorbar(x[finite], mc[finite], yerr=[low[finite], high[finite]], fmt="o", color=colour,
                        markersize=3.5, capsize=2, linewidth=0.8)
            # no walk fell: the interval's low end, pointing up
            ax.plot(x[~finite], part["mfpt_mc_low"].to_numpy(float)[~finite], "^", color=colour, markersize=5)
            if ax is axes[0]:
                handles.append(Line2D([], [], color=colour, marker="o", markersize=3.5, label=label))
        ax.set_yscale("log")
        ax.set_xlabel(r"foot radius $R$ [m]")
        ax.set_title(f"σ = {1000 * std:.3g} mm", loc="left")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("MFPT [steps]")
    handles += [Line2D([], [], color="0.4", label="Markov chain"),
                Line2D([], [], color="0.4", marker="o", linestyle="none", label="Monte Carlo, 95 % interval"),
                Line2D([], [], color="0.4", marker="^", linestyle="none", label="no fall: interval's low end")]
    fig.legend(handles=handles, loc="outside right upper", fontsize=7)
    return fig


@FIGURES.generic_figure(
    "terrain",
    title="Does the foot still matter under feedback? — the numbers",
    shows=("Per foot radius, roughness and controller: the Markov chain's MFPT, the Monte Carlo MFPT with its "
           "95 % interval, and the walks' energy in the measures of the energy study: positive actuator work "
           "per step, and the cost of transport (work over M g times the distance walked) of positive work, of "
           "every actuator's |P| and of the default motors' electrical energy."),
)
def feedback_numbers(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> pd.DataFrame:
    table = feedback_table(tables)
    if table.empty:
        return pd.DataFrame({"note": ["no rough-ground rows with controllers"]})
    out = pd.DataFrame({
        "R [m]": table["radius"], "σ [mm]": 1000 * table["height_std"],
        "controller": [_label(c, i) for c, i in zip(table["controller"], table["information"])],
        "MFPT chain [steps]": table["mfpt_markov"].map(lambda v: f"{v:.3g}"),
        "MFPT Monte Carlo [steps]": [_mc_text(r) for _, r in table.iterrows()],
        **{label: table[name].map(lambda v: f"{v:.3g}") if name in table else "n/a" for name, label in ENERGY},
    })
    order = {label: n for n, (_, label, _) in enumerate(CONTROLLERS)}
    out["_order"] = out["controller"].map(order).fillna(99)
    return out.sort_values(["σ [mm]", "R [m]", "_order"]).drop(columns="_order").reset_index(drop=True)


#: The walks' energy columns the table shows (D140's measures; positive work is the one in use, D142).
ENERGY = (("work_positive", "positive work per step [J]"), ("cot_positive_work", "CoT positive work [-]"),
          ("cot_actuator_abs", "CoT Σ|P_j| [-]"), ("cot_electrical", "CoT electrical [-]"))


def _mc_text(row) -> str:
    """``mfpt_mc [low, high]`` of a row."""
    return f"{row['mfpt_mc']:.3g} [{row['mfpt_mc_low']:.3g}, {row['mfpt_mc_high']:.3g}]"


def _best_radius(rows: pd.DataFrame) -> tuple[float, float, str]:
    """(radius of the longest chain MFPT, that MFPT, its Monte Carlo estimate and interval)."""
    key = rows["mfpt_markov"].replace(np.inf, 1e300)
    best = rows.loc[key.idxmax()]
    return float(best["radius"]), float(best["mfpt_markov"]), _mc_text(best)


@FIGURES.caption(generic=True)
def feedback_finding(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> str:
    table = feedback_table(tables)
    if table.empty:
        return "No rough-ground rows with controllers."
    roughest = table[table["height_std"] == table["height_std"].max()]
    fixed = roughest[roughest["controller"] == "fixed"]
    groups = {key: roughest[(roughest["controller"] == key[0]) & (roughest["information"] == key[1])]
              for key, _, _ in CONTROLLERS}
    groups = {k: v for k, v in groups.items() if len(v)}
    best_key = max(groups, key=lambda k: groups[k]["mfpt_markov"].replace(np.inf, 1e300).max())
    r_fixed, m_fixed, mc_fixed = _best_radius(fixed) if len(fixed) else (float("nan"), float("nan"), "n/a")
    r_best, m_best, mc_best = _best_radius(groups[best_key])
    std = 1000 * float(roughest["height_std"].iloc[0])
    spread = groups[best_key]["mfpt_markov"].replace(np.inf, 1e300)
    ratio = float(spread.max() / max(spread.min(), 1e-300))
    same = np.isclose(r_best, r_fixed)
    first = (f"Under feedback the choice of radius {'stays' if same else 'moves'}: at σ = {std:.3g} mm the best "
             f"controller here ({_label(*best_key)}) walks longest at R = {r_best:.2g} m (chain MFPT {m_best:.3g} "
             f"steps, Monte Carlo {mc_best}) against R = {r_fixed:.2g} m for the fixed path ({m_fixed:.3g}, Monte "
             f"Carlo {mc_fixed}), and across the radii its MFPT varies by a factor {ratio:.3g}, so the foot "
             f"{'still matters' if ratio > 1.5 else 'matters little'}.")
    sentences = [first]
    energy = "cot_positive_work" in table
    for key, rows in groups.items():
        if key == ("fixed", "none") or not len(fixed):
            continue
        merged = rows.merge(fixed, on="radius", suffixes=("", "_fixed"))
        gain = merged["mfpt_markov"] / merged["mfpt_markov_fixed"]
        gain_mc = merged["mfpt_mc"] / merged["mfpt_mc_fixed"]
        cost = (f", cost of transport (positive work) {merged['cot_positive_work'].mean():.3g} against "
                f"{merged['cot_positive_work_fixed'].mean():.3g}" if energy else "")
        sentences.append(f"{_label(*key).capitalize()}: MFPT {gain.min():.2g}-{gain.max():.2g} × the fixed path's "
                         f"over the radii by the chain ({gain_mc.min():.2g}-{gain_mc.max():.2g} × by Monte Carlo)"
                         f"{cost}.")
    mc, low, high = (table[c].to_numpy(float) for c in ("mfpt_mc", "mfpt_mc_low", "mfpt_mc_high"))
    fell = np.isfinite(mc)
    with np.errstate(invalid="ignore"):
        # no walk fell: the interval is [low, inf), widened by 25 % of its low end
        lows = np.where(fell, mc - 1.25 * (mc - low), 0.75 * low)
        highs = np.where(fell, mc + 1.25 * (high - mc), np.inf)
    chain = table["mfpt_markov"].to_numpy(float)
    agree = (chain >= lows) & (chain <= highs)
    sentences.append(f"The chain lies within the Monte Carlo interval widened by 25 % at {int(agree.sum())} of "
                     f"{len(table)} settings.")
    return " ".join(sentences)
