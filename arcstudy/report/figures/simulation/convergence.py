"""The full model's convergence to the cycle from a perturbed start: Fig. 11, which is also the
generic figure of any simulation sweep."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from ...findings import (
    NEUTRAL_RATIO_TOL,
    run_convergence,
)
from ...plotting import (
    line_colours,
    no_data,
)
from ...registry import FigureSet
from ...tables import XI_UNIT_TEX, leg_length
from ..common import (
    MAX_LINE_SAMPLES,
    points_near,
    status_of,
    stride,
    table_named,
)

FIGURES = FigureSet("simulation")

#: Radii of the paper's convergence runs (Fig. 11) [m].
FIG11_RADII = (0.0, 0.5, 0.8, 1.3)


# --------------------------------------------------------------------------------------------------
# Fig. 11

def _fig11_points(tables: Mapping[str, pd.DataFrame]) -> tuple[pd.DataFrame, list[tuple[int, float]]]:
    simulation = table_named(tables, "simulation")
    return simulation, points_near(simulation, FIG11_RADII)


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


@FIGURES.paper_figure(
    "fig11", study="simulation",
    title="Fig. 11 — Convergence of the full-order simulation from a perturbed start",
    shows=("For the radii nearest 0, 0.5, 0.8 and 1.3 m (one colour each): (a) θ3' just before each "
           "impact against the time of that impact, (b) the phase portrait θ3' against θ3, (c) pre-impact "
           "ξ per step from the simulation (line) and the analytic map's one-step prediction (open "
           "markers), (d) |ξ_k − ξ_c| (or |ξ_k+1 − ξ_k| where there is no cycle) on a log scale: a "
           "straight line of slope log δ². Panels (a)–(c) are scaled to the runs that do not diverge; a "
           "diverging run (above the leg length) leaves them and is followed in (d)."),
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
        status = status_of(simulation, point)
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
                take = stride(len(part), max(20, MAX_LINE_SAMPLES // max(rows["step"].nunique(), 1)))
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


@FIGURES.expected_outcome("fig11")
def fig11_expected(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> set[int]:
    """The runs above the leg length that diverge: the outcome the paper expects, not a failure."""
    simulation, chosen = _fig11_points(tables)
    return _diverging_above_leg(simulation, chosen, manifest)


@FIGURES.caption("fig11")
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
        status = status_of(simulation, point)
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


#: A simulation folder that reproduces no paper figure (a user's own sweep) gets these.
FIGURES.also_generic("fig11")
