"""The energy study's figure: Fig. 12 (the energy per step against R)."""

from __future__ import annotations

from collections.abc import Mapping

import pandas as pd
from matplotlib.figure import Figure

from ..findings import monotone_share, value_near, value_span
from ..plotting import mark_leg_length, no_data, reference_line
from ..registry import FigureSet
from ..tables import (
    LABELS,
    leg_length,
    ok_rows,
    valid_rows,
)
from .common import mark_failed_radii, table_named

FIGURES = FigureSet("energy")


# --------------------------------------------------------------------------------------------------
# Fig. 12

@FIGURES.paper_figure(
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
    handles += mark_failed_radii(ax, table_named(tables, "energy"))
    ax.set_xlabel(LABELS["radius"])
    ax.set_ylabel("work per step [J]")
    ax_cot.set_ylabel("cost of transport [-]", color="#b3470c")
    ax_cot.tick_params(axis="y", colors="#b3470c")
    fig.legend(handles=handles, loc="outside upper center", ncol=2)  # four entries do not fit a 7-inch row
    return fig


@FIGURES.caption("fig12")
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


#: An energy folder that reproduces no paper figure (a user's own sweep) gets these.
FIGURES.also_generic("fig12")
