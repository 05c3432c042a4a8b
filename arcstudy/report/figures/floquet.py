"""The Floquet study's figure: the full-order step map's multipliers at the cycle against δ².

One of the ten multipliers belongs to the zero dynamics and must equal the analytic map's δ²; the
other nine are set by the tracking gains and vanish for an exact decoupling (docs/model.md §5,
D16). The figure puts both statements on one page: δ² and that multiplier against R, and every
multiplier's modulus on a log scale.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from ..findings import join_words, value_span
from ..plotting import line_colours, mark_leg_length, no_data, reference_line
from ..registry import FigureSet
from ..tables import axis_label, leg_length, ok_rows

FIGURES = FigureSet("floquet")

#: Moduli below this are drawn at it (an exact 0 has no place on a log axis) [-].
MODULUS_FLOOR = 1e-16


def _floquet(tables: Mapping[str, pd.DataFrame]) -> pd.DataFrame:
    table = tables.get("floquet")
    if table is None:
        raise KeyError(f"no 'floquet' table among {sorted(tables)}")
    return ok_rows(table)


def _per_point(table: pd.DataFrame) -> pd.DataFrame:
    """One row per point: R, δ², the zero-dynamics multiplier and the largest other modulus."""
    rows = []
    for point, part in table.groupby("point", sort=True):
        zero = part[part["is_zero_dynamics"].astype(bool)]
        others = part[~part["is_zero_dynamics"].astype(bool)]
        rows.append({
            "point": point, "radius": float(part["radius"].iloc[0]), "delta2": float(part["delta2"].iloc[0]),
            "multiplier": float(zero["real"].iloc[0]) if len(zero) else np.nan,
            "largest_other": float(others["modulus"].max()) if len(others) else np.nan,
        })
    return pd.DataFrame(rows).sort_values("radius")


@FIGURES.generic_figure(
    "floquet",
    title="Floquet multipliers of the full-order step map against δ²",
    shows=("(a) δ² of the analytic Poincaré map (line) and the zero-dynamics multiplier of the full-order "
           "step map at the cycle, from central differences of simulated steps (open circles), against R. "
           "(b) The modulus of every multiplier on a log scale (one colour per R): the zero-dynamics one "
           "near δ², the other nine, set by the tracking gains, far below it."),
)
def floquet_multipliers(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> Figure:
    """δ² against the zero-dynamics multiplier, and every multiplier's modulus."""
    table = _floquet(tables)
    fig = Figure(figsize=(8.6, 3.3), layout="constrained")
    left, right = fig.subplots(1, 2)
    left.set_title(r"(a) $\delta^2$ and the slow multiplier", loc="left")
    right.set_title("(b) moduli of all ten multipliers", loc="left")
    if table.empty:
        no_data(left)
        no_data(right)
        return fig
    points = _per_point(table)
    left.plot(points["radius"], points["delta2"], color="0.2", linewidth=1.2, marker=".", label=r"$\delta^2$ (map)")
    left.plot(points["radius"], points["multiplier"], linestyle="none", marker="o", markersize=8,
              markerfacecolor="none", markeredgecolor="#c23b22", label="zero-dynamics multiplier")
    reference_line(left, 1.0)
    mark_leg_length(left, leg_length(manifest))
    left.set_xlabel(axis_label("radius"))
    left.set_ylabel(r"$\delta^2$, multiplier [-]")
    left.legend(loc="lower right", fontsize=7.5)

    colours = line_colours(len(points), "plasma")
    for colour, (_, row) in zip(colours, points.iterrows()):
        part = table[table["point"] == row["point"]]
        zero = part["is_zero_dynamics"].astype(bool).to_numpy()
        moduli = np.maximum(part["modulus"].to_numpy(float), MODULUS_FLOOR)
        x = np.full(len(part), row["radius"])
        right.plot(x[~zero], moduli[~zero], linestyle="none", marker="_", markersize=14, color=colour)
        right.plot(x[zero], moduli[zero], linestyle="none", marker="o", markersize=6, color=colour)
    right.set_yscale("log")
    right.set_xlabel(axis_label("radius"))
    right.set_ylabel("|multiplier| [-]")
    right.legend(handles=[Line2D([], [], linestyle="none", marker="o", color="0.3", label="zero dynamics"),
                          Line2D([], [], linestyle="none", marker="_", markersize=12, color="0.3",
                                 label="the other nine")], loc="center right", fontsize=7.5)
    return fig


@FIGURES.caption("floquet", generic=True)
def floquet_finding(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> str:
    """How closely the slow multiplier matches δ², and how small the others are."""
    table = _floquet(tables)
    if table.empty:
        return "No valid points."
    points = _per_point(table)
    radii = join_words([f"{r:.2g}" for r in points["radius"]])
    relative = (points["multiplier"] - points["delta2"]).abs() / points["delta2"].abs()
    others = points["largest_other"]
    text = (f"At R = {radii} m the zero-dynamics multiplier equals the analytic δ² "
            f"({value_span(points['delta2'].min(), points['delta2'].max(), '.4f')}) to "
            f"{relative.max():.1g} relative at worst; the other nine multipliers have moduli below "
            f"{others.max():.1g}, so the motion off the path dies out within a step and the stability of "
            "the full model is the zero dynamics' δ².")
    if (points["delta2"] >= 1).any() or (points["multiplier"].abs() >= 1).any():
        text += " Where δ² ≥ 1 the cycle is not stable."
    return text
