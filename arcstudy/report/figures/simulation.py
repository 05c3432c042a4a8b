"""The simulation study's figures: Fig. 3 (stick diagrams), Fig. 4 (time responses) and
Fig. 11 (convergence of the full model to the cycle)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from ...model.drawing import stick_segments
from ..findings import (
    NEUTRAL_RATIO_TOL,
    join_words,
    run_convergence,
    value_span,
)
from ..plotting import (
    draw_stick_figure,
    ensure_span,
    line_colours,
    no_data,
    stick_legend_handles,
)
from ..manifest import robot_of
from ..registry import FigureSet
from ..tables import XI_UNIT_TEX, leg_length
from .common import (
    fmt_list,
    frame_rows,
    MAX_LINE_SAMPLES,
    points_near,
    status_of,
    step_of,
    step_words,
    stride,
    table_named,
)

FIGURES = FigureSet("simulation")


# ==================================================================================================
# Figs 3-7 and 10-12, Tables 1-2: the simulation, CoM, profile, basin, energy and calibration studies

#: Radii the paper shows in its stick diagrams (Fig. 3), time responses (Fig. 4) and convergence
#: runs (Fig. 11) [m].
FIG03_RADII = (0.0, 0.2, 0.5, 0.7)
FIG04_RADIUS = 0.5
FIG11_RADII = (0.0, 0.5, 0.8, 1.3)
#: Frames per step in the stick diagrams.


# --------------------------------------------------------------------------------------------------
# Fig. 3

@FIGURES.paper_figure(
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
    chosen = points_near(trajectory, FIG03_RADII)
    fig = Figure(figsize=(11, 3.6), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, max(len(chosen), 1)))
    if not chosen:
        no_data(axes[0], "no trajectory")
        return fig
    spans = []
    for ax, (point, r) in zip(axes, chosen):
        rows = trajectory[trajectory["point"] == point]
        step = step_of(rows)
        rows = rows[rows["step"] == step].sort_values("t")
        robot = robot_of(manifest, r)
        frames = frame_rows(rows)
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
        status = status_of(trajectory, point)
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


@FIGURES.caption("fig03")
def fig03_finding(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> str:
    """Radii drawn, step length and duration of the step drawn, lowest swing-foot clearance."""
    trajectory = table_named(tables, "trajectory")
    chosen = points_near(trajectory, FIG03_RADII)
    if not chosen:
        return "No trajectory to draw."
    parts = []
    for point, r in chosen:
        rows = trajectory[trajectory["point"] == point]
        step = step_of(rows)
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
        sentence += f" (Nearest radii available to the paper's {fmt_list(FIG03_RADII, 1, 'm')}.)"
    return sentence


# --------------------------------------------------------------------------------------------------
# Fig. 4

def _fig04_rows(trajectory: pd.DataFrame) -> tuple[pd.DataFrame, float, int]:
    """The last two simulated steps of the point nearest R = 0.5 m, with physical-leg columns."""
    (point, r), = points_near(trajectory, (FIG04_RADIUS,))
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


@FIGURES.paper_figure(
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


@FIGURES.caption("fig04")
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
    parts.append(f"step durations {fmt_list(durations.to_numpy(float), 3, 's')}")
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


#: A simulation folder whose name lists no paper figure (a user's own sweep) gets these.
FIGURES.also_generic("fig11")
