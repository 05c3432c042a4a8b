"""The report's section "The same gait on a soft-contact engine" (issue 24).

Generic figures of the ``soft_contact`` study: the paper's gaits on MuJoCo's plant against the rigid
simulation and the analytic map (against R), or, for one radius and several MuJoCo settings, how
the difference moves with the contact (the convergence and sensitivity tables). The captions are
computed from the tables, including where the two models disagree and the measured reasons.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from ..plotting import no_data
from ..registry import FigureSet

FIGURES = FigureSet("soft_contact")

TITLE = "The same gait on a soft-contact engine"

#: (column suffix, label, colour, line style, marker); the map's xi is the column xi_c
_ENGINES = (("map", "analytic map", "0.3", "-", None), ("rigid", "rigid simulation", "#2166ac", "--", "o"),
            ("mujoco", "MuJoCo", "#b2182b", "-", "s"))


def _table(tables: Mapping[str, pd.DataFrame]) -> pd.DataFrame:
    return tables.get("soft_contact", pd.DataFrame())


def _by_radius(table: pd.DataFrame) -> bool:
    """Whether the table compares radii (or is one row) rather than MuJoCo settings."""
    return table["radius"].nunique() > 1 or len(table) == 1


def _setting_label(row) -> str:
    return (f"dt {row['timestep'] * 1e3:g} ms, tc {row['solref_time'] * 1e3:g} ms, "
            f"z {row['solref_damping']:g}, d0 {row['solimp_d0']:g}")


@FIGURES.generic_figure(
    "soft_contact",
    title=f"{TITLE} — cycle, period and δ² against the rigid model",
    shows=("Left to right: the mean pre-impact ξ, the mean step period and δ² (the decay per step of a 10 % "
           "perturbation of ξ) of the same gait, on MuJoCo's plant of the exported robot (the tool's own "
           "controller at 1 kHz), in the tool's rigid simulation and on the analytic map; against the foot "
           "radius R, or, for one radius, against MuJoCo's contact time constant (solref[0], log scale; "
           "the timestep beside each point). A soft contact lets the foot sink and slide, and an impact "
           "last milliseconds with both feet on the ground: the rigid model has none of these."),
)
def soft_contact_comparison(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> Figure:
    table = _table(tables)
    fig = Figure(figsize=(9.6, 3.2), layout="constrained")
    axes = fig.subplots(1, 3)
    if table.empty or "xi_mujoco" not in table:
        for ax in axes:
            no_data(ax)
        return fig
    table = table.sort_values(["radius", "solref_time", "timestep"])
    by_radius = _by_radius(table)
    x = table["radius"] if by_radius else table["solref_time"] * 1e3
    for ax, key, label in zip(axes, ("xi", "period", "delta2"),
                              (r"pre-impact $\xi$ [(kg m$^2$ s$^{-1}$)$^2$]", "step period [s]", r"$\delta^2$ [-]")):
        for engine, name, colour, style, marker in _ENGINES:
            column = "xi_c" if (key, engine) == ("xi", "map") else f"{key}_{engine}"
            if column not in table or table[column].isna().all():
                continue
            wide = dict(linewidth=3.5, alpha=0.45) if engine == "map" else {}  # visible under the rigid line
            ax.plot(x, table[column], color=colour, linestyle=style, marker=marker, markersize=4, label=name, **wide)
        if key == "xi" and "xi_cycle_mujoco" in table and table["xi_cycle_mujoco"].notna().any():
            ax.plot(x, table["xi_cycle_mujoco"], color="#b2182b", linestyle=":", marker="^", markersize=4,
                    label="MuJoCo's cycle (fit)")
        ax.set_ylabel(label)
        if by_radius:
            ax.set_xlabel(r"foot radius $R$ [m]")
        else:
            ax.set_xscale("log")
            ax.set_xlabel("MuJoCo contact time constant [ms]")
            for xv, yv, dt in zip(x, table.get(f"{key}_mujoco", x * np.nan), table["timestep"]):
                if np.isfinite(yv):
                    ax.annotate(f"{dt * 1e3:g} ms", (xv, yv), textcoords="offset points", xytext=(3, 3), fontsize=6)
    axes[0].legend(fontsize=7)
    return fig


@FIGURES.caption("soft_contact", generic=True)
def soft_contact_finding(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> str:
    return soft_contact_text(_table(tables))


def soft_contact_text(table: pd.DataFrame) -> str:
    """Where MuJoCo and the rigid model agree and disagree, and the measured reasons, in words."""
    if table.empty or "xi_mujoco" not in table:
        return "No soft-contact comparison in this folder."
    parts = []
    walked = table[table["status"].astype(str) == "ok"]
    fell = table[table["status"].astype(str) != "ok"]
    if _by_radius(table):
        for _, row in table.sort_values("radius").iterrows():
            if row["status"] != "ok":
                parts.append(f"R = {row['radius']:g} m does not walk on MuJoCo's plant ({row['status']}: "
                             f"{row['reason']}).")
                continue
            parts.append(f"R = {row['radius']:g} m: MuJoCo's mean pre-impact ξ {row['xi_mujoco']:.3f} against the "
                         f"rigid {row['xi_rigid']:.3f} ({100 * row['xi_diff']:+.2f} %), period "
                         f"{100 * row['period_diff']:+.2f} %, δ² {row['delta2_mujoco']:.4f} against the map's "
                         f"{row['delta2_map']:.4f}" + (f"; MuJoCo's own cycle (fit over both runs) at ξ = "
                                                       f"{row['xi_cycle_mujoco']:.2f} ("
                                                       f"{100 * (row['xi_cycle_mujoco'] / row['xi_c'] - 1):+.1f} % "
                                                       "from the map's)" if np.isfinite(row["xi_cycle_mujoco"]) else "")
                         + ".")
    else:
        ordered = table.sort_values(["solref_time", "timestep"], ascending=False)
        for _, row in ordered.iterrows():
            parts.append(f"{_setting_label(row)}: ξ {100 * row['xi_diff']:+.2f} %, period "
                         f"{100 * row['period_diff']:+.2f} %" + ("" if row["status"] == "ok" else f" ({row['status']})")
                         + ".")
        stiff = ordered.iloc[-1]
        ok = ordered[ordered["status"].astype(str) == "ok"]
        shrinks = len(ok) >= 3 and all(np.all(np.diff(np.abs(ok[c].to_numpy())) < 0) for c in ("xi_diff", "period_diff"))
        if len(ok) >= 3:
            parts.append("Ordered from the softest contact to the stiffest (then by timestep), both differences "
                         + ("shrink at every step." if shrinks else "do not shrink at every step."))
        if stiff["status"] == "ok":
            agree = max(abs(stiff["xi_diff"]), abs(stiff["period_diff"])) < 0.02
            parts.append(f"At the stiffest setting MuJoCo and the rigid model {'agree' if agree else 'differ by more than'}"
                         f" {'within ' if agree else ''}2 % in both.")
    if not walked.empty:
        xi_low = (walked["xi_diff"] < 0).mean() >= 0.5
        parts.append(
            "Why they disagree, as measured: the compliant contact lets the stance foot sink "
            f"(up to {1e3 * walked['penetration'].max():.2g} mm) and creep from rolling (up to "
            f"{1e3 * walked['slip'].max():.2g} mm per step); each impact lasts "
            f"{1e3 * walked['double_support'].min():.2g}–{1e3 * walked['double_support'].max():.2g} ms with "
            "both feet on the ground instead of an instant, during which the controller still tracks the "
            "single-support path; " + ("so MuJoCo loses more energy per step and walks at a lower ξ and a "
                                       "longer period." if xi_low else
                                       "MuJoCo's ξ comes out above the rigid model's here."))
    if not fell.empty and _by_radius(table):
        parts.append(f"{len(fell)} of {len(table)} gaits did not complete their MuJoCo runs.")
    return " ".join(parts)


@FIGURES.generic_figure(
    "soft_contact",
    title=f"{TITLE} — the comparison table",
    shows=("One row per gait and MuJoCo setting: differences of MuJoCo's mean pre-impact ξ and step period "
           "from the rigid simulation's, speeds, δ² of the three, MuJoCo's double-support time, the stance "
           "foot's slip and penetration, and the run's outcome."),
)
def soft_contact_table(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> pd.DataFrame:
    table = _table(tables)
    if table.empty or "xi_mujoco" not in table:
        return pd.DataFrame({"note": ["no soft-contact comparison"]})
    out = pd.DataFrame({
        "R [m]": table["radius"],
        "timestep [ms]": 1e3 * table["timestep"],
        "solref [ms, -]": [f"{1e3 * a:g}, {b:g}" for a, b in zip(table["solref_time"], table["solref_damping"])],
        "μ [-]": table["friction"],
        "ξ rigid": table["xi_rigid"].round(4),
        "ξ MuJoCo": table["xi_mujoco"].round(4),
        "Δξ [%]": (100 * table["xi_diff"]).round(3),
        "period rigid [s]": table["period_rigid"].round(4),
        "Δperiod [%]": (100 * table["period_diff"]).round(3),
        "speed rigid [m/s]": table["speed_rigid"].round(4),
        "speed MuJoCo [m/s]": table["speed_mujoco"].round(4),
        "δ² map": table["delta2_map"].round(4),
        "δ² rigid": table["delta2_rigid"].round(4),
        "δ² MuJoCo": table["delta2_mujoco"].round(4),
        "double support [ms]": (1e3 * table["double_support"]).round(2),
        "slip [mm]": (1e3 * table["slip"]).round(3),
        "sink [mm]": (1e3 * table["penetration"]).round(3),
        "status": table["status"],
    })
    return out.reset_index(drop=True)


