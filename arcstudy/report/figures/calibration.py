"""The calibration study's table: Table 2 (the torso angle that gives each radius the
paper's cycle)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd

from ..findings import value_span
from ..registry import FigureSet
from ..tables import XI_UNIT, ok_rows
from .common import table_named

FIGURES = FigureSet("calibration")


#: cycle has xi_c(th3_f) = 16.27 (docs/model.md §8).
PAPER_TABLE2 = {0.0: -0.060, 0.1: -0.051, 0.2: -0.043, 0.3: -0.034, 0.4: -0.026,
                0.5: -0.018, 0.6: -0.011, 0.7: -0.004, 0.8: 0.002}


def calibration_comparison(calibration: pd.DataFrame) -> pd.DataFrame:
    """Table 2 rows: radius, torso angle found, the paper's, their difference, xi_c reached."""
    rows = ok_rows(calibration).sort_values("radius")
    paper = [next((v for k, v in PAPER_TABLE2.items() if np.isclose(k, r, atol=1e-6)), np.nan)
             for r in rows["radius"].astype(float)]
    frame = pd.DataFrame({
        "radius [m]": rows["radius"].astype(float).to_numpy(),
        "torso angle found [rad]": rows["torso_angle"].astype(float).to_numpy(),
        "paper's torso angle [rad]": paper,
    })
    frame["difference [rad]"] = frame["torso angle found [rad]"] - frame["paper's torso angle [rad]"]
    frame[f"ξ_c reached [{XI_UNIT}]"] = rows["xi_c"].astype(float).to_numpy()
    return frame


@FIGURES.paper_figure(
    "table02", study="calibration",
    title="Table 2 — Torso angle at impact per foot radius",
    shows=("For each foot radius, the torso angle at impact the calibration finds so that the cycle "
           "has the target ξ_c(θ3f), next to the paper's, and the ξ_c reached."),
    paper=("Torso angles chosen so that every cycle has ξ_c(θ3f) = 16.27: R 0 → −0.060 rad, 0.1 → −0.051, "
           "0.2 → −0.043, 0.3 → −0.034, 0.4 → −0.026, 0.5 → −0.018, 0.6 → −0.011, 0.7 → −0.004, 0.8 → +0.002."),
)
def table02_calibration(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> pd.DataFrame:
    """Table 2: the calibrated torso angles against the paper's (for the paper's robot only)."""
    from ..robots import is_paper_robot

    calibration = table_named(tables, "calibration")
    frame = calibration_comparison(calibration)
    if not is_paper_robot(manifest):
        frame = frame.drop(columns=["paper's torso angle [rad]", "difference [rad]"])
    if "speed" in calibration:
        frame["cycle speed [m/s]"] = ok_rows(calibration).sort_values("radius")["speed"].astype(float).to_numpy()
    return frame


@FIGURES.caption("table02")
def table02_finding(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> str:
    """Largest difference from the paper's torso angles, the target and the xi_c reached."""
    from ..robots import is_paper_robot

    calibration = table_named(tables, "calibration")
    frame = calibration_comparison(calibration)
    if frame.empty:
        return "No calibrated radii."
    if not is_paper_robot(manifest):
        torso = frame["torso angle found [rad]"]
        text = (f"Another robot than the paper's: its torso angles run from {torso.iloc[0]:+.4f} rad at "
                f"R = {frame['radius [m]'].iloc[0]:.2f} m to {torso.iloc[-1]:+.4f} rad at "
                f"R = {frame['radius [m]'].iloc[-1]:.2f} m; the paper's Table 2 is for its own robot and "
                "is not compared.")
        speed = calibration["speed_target"].astype(float).dropna() if "speed_target" in calibration else []
        if len(speed):
            text += f" Target: a cycle walking at {speed.iloc[0]:.4g} m/s."
        return text
    diff = frame["difference [rad]"].abs()
    target = calibration["xi_target"].astype(float).dropna() if "xi_target" in calibration else pd.Series(dtype=float)
    xi = frame.iloc[:, -1]
    sentences = []
    if diff.notna().any():
        k = diff.idxmax()
        sentences.append(f"The torso angles differ from the paper's by at most {diff.max():.4f} rad "
                         f"(at R = {frame.loc[k, 'radius [m]']:.2f} m; mean |difference| {diff.mean():.4f} rad "
                         f"over {int(diff.notna().sum())} radii).")
        trend = np.sign(np.diff(frame["torso angle found [rad]"].to_numpy(float)))
        sentences.append("Like the paper's, they " + ("increase" if (trend > 0).all() else "do not all increase")
                         + " with R.")
    if len(target):
        sentences.append(f"Target ξ_c = {target.iloc[0]:.4g}; reached {value_span(xi.min(), xi.max(), '.4g')}.")
    return " ".join(sentences)


#: A calibration folder that reproduces no paper figure (a user's own sweep) gets these.
FIGURES.also_generic("table02")
