"""The profile study's figure: Fig. 7 (the terms of the map along a step)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from ...model.paper import PAPER_XI_C
from ..findings import value_span
from ..plotting import (
    no_data,
    radius_colorbar,
    radius_colour,
    radius_norm,
    reference_line,
)
from ..registry import FigureSet
from ..tables import XI_UNIT_TEX, ok_rows, valid_rows
from .common import table_named

FIGURES = FigureSet("profile")


# --------------------------------------------------------------------------------------------------
# Fig. 7

@FIGURES.paper_figure(
    "fig07", study="profile",
    title="Fig. 7 — The analytic solution over the single-support phase",
    shows=("Against θ3 (the step runs from +0.12 to −0.12 rad, left to right): δ_ss(θ3), V(θ3), "
           "I_σ(θ3) (the moment of inertia about the contact point) and ξ(θ3) on the cycle, one "
           "line per foot radius (colour)."),
    paper=("ξ_c(θ3f) = ξ(−0.12) = 16.27 for every cycle (Table 2 calibrates the torso angle for it); "
           "δ_ss(−0.12) is very close to 1; I_σ is always positive and varies little."),
)
def fig07_profiles(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> Figure:
    """Fig. 7: delta_ss, V, I_sigma and xi against th3, one line per R."""
    profile = ok_rows(table_named(tables, "profile"))
    radii = np.unique(profile["radius"].astype(float).round(9))
    norm = radius_norm(radii)
    fig = Figure(figsize=(11, 3.4), layout="constrained")
    axes = fig.subplots(1, 4, sharex=True)
    panels = [("delta_ss", r"(a) $\delta_{ss}(\theta_3)$", r"$\delta_{ss}$ [-]"),
              ("V", r"(b) $V(\theta_3)$", r"$V$ " + f"[{XI_UNIT_TEX}]"),
              ("I_sigma", r"(c) $I_\sigma(\theta_3)$", r"$I_\sigma$ [kg m$^2$]"),
              ("xi", r"(d) $\xi(\theta_3)$ on the cycle", r"$\xi$ " + f"[{XI_UNIT_TEX}]")]
    for ax, (name, title, ylabel) in zip(axes, panels):
        ax.set_title(title, loc="left")
        ax.set_ylabel(ylabel)
        ax.set_xlabel(r"$\theta_3$ [rad]")
        if name not in profile or profile.empty:
            no_data(ax)
            continue
        for r in radii:
            rows = profile[np.isclose(profile["radius"].astype(float), r)].sort_values("th3")
            ax.plot(rows["th3"], rows[name], color=radius_colour(norm, r), linewidth=1.1)
    reference_line(axes[0], 1.0)
    reference_line(axes[1], 0.0)
    if len(profile):
        axes[0].set_xlim(float(profile["th3"].max()), float(profile["th3"].min()))
    radius_colorbar(fig, list(axes), norm)
    return fig


@FIGURES.caption("fig07")
def fig07_finding(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> str:
    """xi at th3_f on each cycle, delta_ss at th3_f, and the range of I_sigma."""
    profile = valid_rows(tables, "profile")
    finals = profile.loc[profile.groupby(profile["radius"].astype(float).round(9))["th3"].idxmin()]
    sentences = []
    xi_f = finals["xi"].astype(float) if "xi" in finals else pd.Series(dtype=float)
    if xi_f.notna().any():
        from ..robots import calibrated_speed, calibrated_to_paper_speed

        speed = calibrated_speed(manifest)
        target = (f"calibrated to a walking speed of {speed:.4g} m/s, not to the paper's ξ_c" if speed is not None
                  else "calibrated to the paper robot's walking speed, not to the paper's ξ_c"
                  if calibrated_to_paper_speed(manifest) else f"paper: {PAPER_XI_C} for all R")
        sentences.append(f"ξ(θ3f) on the cycle is {value_span(xi_f.min(), xi_f.max(), '.2f')} "
                         f"({target}) over {int(xi_f.notna().sum())} radii with a cycle"
                         + (f"; {int(xi_f.isna().sum())} without a cycle" if xi_f.isna().any() else "") + ".")
    d = finals["delta_ss"].astype(float)
    sentences.append(f"δ_ss(θ3f) is {value_span(d.min(), d.max(), '.5f')}.")
    if "I_sigma" in profile:
        i_sigma = profile["I_sigma"].astype(float)
        spread = profile.groupby(profile["radius"].astype(float).round(9))["I_sigma"].agg(
            lambda s: (s.max() - s.min()) / s.mean())
        sentences.append(f"I_σ stays between {i_sigma.min():.3f} and {i_sigma.max():.3f} kg m² "
                         f"({'always positive' if (i_sigma > 0).all() else 'NOT always positive'}); "
                         f"it varies by at most {spread.max() * 100:.1f} % over a step.")
    return " ".join(sentences)


#: A profile folder that reproduces no paper figure (a user's own sweep) gets these.
FIGURES.also_generic("fig07")
