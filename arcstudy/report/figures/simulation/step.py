"""One step of the simulated gait: Fig. 3 (stick diagrams of one step, to scale) and Fig. 4 (the
time responses of the cyclic motion at R = 0.5 m)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from ....model.drawing import stick_segments
from ...findings import (
    join_words,
    value_span,
)
from ...plotting import (
    draw_stick_figure,
    ensure_span,
    no_data,
    stick_legend_handles,
)
from ...manifest import robot_of
from ...registry import FigureSet
from ..common import (
    fmt_list,
    frame_rows,
    points_near,
    status_of,
    step_of,
    step_words,
    table_named,
)

FIGURES = FigureSet("simulation")

#: Radii the paper shows in its stick diagrams (Fig. 3) and time responses (Fig. 4) [m].
FIG03_RADII = (0.0, 0.2, 0.5, 0.7)
FIG04_RADIUS = 0.5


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
