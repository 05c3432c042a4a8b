"""The CoM study's figures: Figs 5 and 6 (the centre of mass over a step, the biped beside the
simple model)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from ..findings import value_span
from ..plotting import (
    arrow,
    no_data,
    radius_colorbar,
    radius_colour,
    radius_norm,
    reference_line,
)
from ..registry import FigureSet
from ..tables import (
    leg_length,
    ok_rows,
    valid_rows,
)
from .common import fmt_list, table_named

FIGURES = FigureSet("com")


# --------------------------------------------------------------------------------------------------
# Figs 5 and 6

def simple_models(tables: Mapping[str, pd.DataFrame]) -> dict[float, pd.DataFrame]:
    """The com study's ``simple_model`` rows by radius (rounded), each in path order; {} without the table."""
    table = tables.get("simple_model")
    if table is None:
        return {}
    table = ok_rows(table)
    return {float(r): rows for r, rows in table.groupby(table["radius"].astype(float).round(9), sort=True)}


@FIGURES.paper_figure(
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
    models = simple_models(tables)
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
        model = models.get(float(np.round(r, 9)))
        if model is None or model.empty:
            continue
        x, y = model["x_H"].to_numpy(float), model["y_H"].to_numpy(float)
        right.plot(x, y, color=colour)
        length = 0.12 * (x.max() - x.min())
        first = model.iloc[0]
        arrow(right, (x[-1], y[-1]), length * np.array([first["pre_impact_x"], first["pre_impact_y"]]), colour,
              width=0.9, head=5)
        arrow(right, (x[0], y[0]), length * np.array([first["post_impact_x"], first["post_impact_y"]]), colour,
              width=0.9, head=5)
    if path.empty:
        no_data(left)
    if not models:
        no_data(right, "no simple_model table (a sweep of before it: rerun the sweep)")
    for ax in (left, right):
        ax.set_xlabel("x (step frame) [m]")
        ax.margins(x=0.12, y=0.12)
    left.set_ylabel(r"CoM height $y_G$ [m]")
    right.set_ylabel(r"hip (= CoM) height $y_H$ [m]")
    radius_colorbar(fig, [left, right], norm)
    return fig


@FIGURES.caption("fig05")
def fig05_finding(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> str:
    """CoM height variation per R, and the simple model's sign of the impact vertical velocities."""
    path = ok_rows(table_named(tables, "com_path"))
    leg = leg_length(manifest)
    radii = np.unique(path["radius"].astype(float).round(9))
    if not len(radii):
        return "No CoM paths."
    drops = path.groupby(path["radius"].astype(float).round(9))["y_G"].agg(lambda y: y.max() - y.min())
    sentences = [f"The biped's CoM height varies by {drops.iloc[0] * 1000:.1f} mm over the step at "
                 f"R = {drops.index[0]:.2f} m and {drops.iloc[-1] * 1000:.1f} mm at R = {drops.index[-1]:.2f} m "
                 f"(peak height from {path['y_G'].max():.3f} m)."]
    models = simple_models(tables)
    if not models:
        return " ".join(sentences)
    up_pre = [r for r, rows in models.items() if float(rows["pre_impact_y"].iloc[0]) > 1e-12]
    if up_pre:
        sentences.append(f"In the simple model the hip moves up just before impact for R > l: at "
                         f"{len(up_pre)} of {len(models)} radii, from R = {min(up_pre):.2f} m "
                         f"(l = {leg:.2f} m).")
    else:
        sentences.append(f"In the simple model the hip moves down just before impact at every radius shown "
                         f"(all R ≤ l = {leg:.2f} m).")
    return " ".join(sentences)


@FIGURES.paper_figure(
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


@FIGURES.caption("fig06")
def fig06_finding(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> str:
    """Sign of the pre-impact vertical CoM velocity at every R; the range of the jump."""
    com = valid_rows(tables, "com")
    vy = com["vy_pre"].astype(float)
    r = com["radius"].astype(float)
    down = int((vy < 0).sum())
    sentence = (f"The pre-impact vertical CoM velocity is downward at {down} of {len(com)} radii "
                f"(R = {value_span(r.min(), r.max(), '.2f', 'm')}; {value_span(vy.min(), vy.max(), '.3f', 'm/s')})")
    if down < len(com):
        sentence += f"; upward at R = {fmt_list(r[vy >= 0], 2, 'm')}"
    post = com["vy_post"].astype(float)
    sentence += (f". After impact it is {value_span(post.min(), post.max(), '.3f', 'm/s')}; the horizontal velocity "
                 f"drops from {com['vx_pre'].mean():.3f} to {com['vx_post'].mean():.3f} m/s on average.")
    return sentence


#: A com folder that reproduces no paper figure (a user's own sweep) gets these.
FIGURES.also_generic("fig05", "fig06")
