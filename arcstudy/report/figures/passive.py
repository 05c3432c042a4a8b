"""Report figure "Passive walking, side by side" and the checks of the paper's §6.2-6.3 claims.

The passive walker's speed and totter modes (``study: passive``) are drawn against R/l with, on the
same axis, the controlled biped's delta^2 (its stability study, Fig. 8's or Fig. 9's directory) and
both basins. Each curve comes from its own model's table in the same report build, which hands the
figure those folders explicitly (``reads=("stability", "basin")``: the ``others`` argument);
nothing is taken from the paper.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.ticker import FixedLocator, FormatStrFormatter, NullFormatter

from ..lookup import find_table
from ..findings import crossings, monotone_share
from ..plotting import no_data
from ..registry import FigureSet
from ..tables import leg_length, ok_rows

FIGURES = FigureSet("passive")

#: The controlled biped's step angle drawn beside the passive walker: the paper's gait [rad].
BIPED_STEP_ANGLE = 0.24
#: One colour per slope (two slopes in the paper config).
SLOPE_COLOURS = ["tab:blue", "tab:orange"]
#: Relative tolerance below which two moduli are one complex pair's.
PAIR_TOL = 1e-7


def _passive(tables: Mapping[str, pd.DataFrame]) -> pd.DataFrame:
    frame = tables.get("passive")
    if frame is None:
        frame = next(iter(tables.values()))
    return frame


def _by_slope(frame: pd.DataFrame) -> list[tuple[float, pd.DataFrame]]:
    return [(float(g), part.sort_values("radius_ratio"))
            for g, part in frame.groupby(frame["slope"].astype(float).round(12), sort=False)]


def mode_gap(rows: pd.DataFrame) -> np.ndarray:
    """|speed mode| - |totter mode| per row, signed across the crossing.

    Below the crossing the eigenvector best aligned with d x*/d slope is one of a complex pair, so
    speed and totter are the two members and have one modulus; the gap is then that of the third,
    real eigenvalue (the one that is the speed mode beyond the crossing) to the pair.
    """
    speed = rows["speed_mode"].to_numpy(float)
    totter = rows["totter_mode"].to_numpy(float)
    total = rows[["eig1_abs", "eig2_abs", "eig3_abs"]].to_numpy(float).sum(axis=1)
    paired = np.abs(speed - totter) <= PAIR_TOL * np.maximum(speed, 1e-300)
    return np.where(paired, (total - speed - totter) - totter, speed - totter)


def mode_crossing(rows: pd.DataFrame) -> float | None:
    """R/l where the rising (speed) mode overtakes the falling (totter) one; None if it does not."""
    rows = ok_rows(rows)
    rows = rows[rows["gait_found"].astype(bool)]
    if len(rows) < 2:
        return None
    found = crossings(rows["radius_ratio"].to_numpy(float), mode_gap(rows), 0.0)
    return found[0] if found else None


def branch_end(part: pd.DataFrame) -> tuple[float | None, float | None]:
    """(last R/l with a gait, first R/l beyond it without one) of one slope's rows."""
    part = part.sort_values("radius_ratio")
    found = part["gait_found"].fillna(False).astype(bool).to_numpy()
    x = part["radius_ratio"].to_numpy(float)
    if not found.any():
        return None, (float(x[0]) if len(x) else None)
    last = int(np.flatnonzero(found)[-1])
    return float(x[last]), (float(x[last + 1]) if last + 1 < len(x) else None)


def controlled_delta2(others: Sequence = ()):
    """(R/l, delta^2, leg length) of the controlled biped at the paper's step angle, from the
    report's stability directory among ``others`` (Fig. 8's, else Fig. 9's), or None."""
    found = find_table(others, "stability", keys=("fig08", "fig09"), studies=("stability",))
    if found is None:
        return None
    frame, manifest = found
    if "step_angle" in frame:
        angles = frame["step_angle"].astype(float)
        frame = frame[np.isclose(angles, angles.iloc[(angles - BIPED_STEP_ANGLE).abs().argmin()])]
    frame = frame.sort_values("radius")
    leg = leg_length(manifest)
    return frame["radius"].to_numpy(float) / leg, frame["delta2"].to_numpy(float), leg


def controlled_basin(others: Sequence = ()):
    """(R/l, lowest and highest speed scale sqrt(xi / xi_c)) of the controlled biped's basin
    (Fig. 10's directory), or None: xi is the square of the angular momentum about the contact
    point, so sqrt(xi / xi_c) scales the speed as s scales the passive walker's stance rate."""
    found = find_table(others, "basin", keys=("fig10",), studies=("basin",))
    if found is None:
        return None
    frame, manifest = found
    frame = frame.sort_values("radius")
    xi_c = frame["xi_c"].astype(float).to_numpy()
    low = np.sqrt(frame["xi_min"].astype(float).to_numpy() / xi_c)
    high = np.sqrt(frame["xi_max"].astype(float).to_numpy() / xi_c)
    return frame["radius"].to_numpy(float) / leg_length(manifest), low, high


@FIGURES.generic_figure(
    "passive",
    title="Passive walking, side by side",
    shows=("Top: eigenvalue moduli of the passive compass gait's step map against R/l, one colour per "
           "slope: speed mode (solid, circles), totter mode (dashed, squares), all three moduli (dots); "
           "the crossing of the rising and the falling mode is marked (dotted vertical line), the end of "
           "the gait branch by ×. Black: the controlled biped's δ² at step angle 0.24 rad from its "
           "stability study. Bottom: basin widths in the scale s of the initial speed (passive: s·θ̇* "
           "surviving 50 steps; controlled: √(ξ/ξ_c) between ξ_min and ξ_max)."),
    reads=("stability", "basin"),
)
def passive_side_by_side(tables: Mapping[str, pd.DataFrame], manifest: Mapping, others: Sequence = ()) -> Figure:
    """Speed and totter modes vs R/l beside the controlled delta^2; both basins vs R/l."""
    frame = _passive(tables)
    fig = Figure(figsize=(10.0, 7.0), layout="constrained")
    top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=(3, 2))
    groups = _by_slope(frame)
    for k, ((slope, part), colour) in enumerate(zip(groups, SLOPE_COLOURS * (1 + len(groups) // 2))):
        rows = part[part["gait_found"].fillna(False).astype(bool)]
        x = rows["radius_ratio"].to_numpy(float)
        for name in ("eig1_abs", "eig2_abs", "eig3_abs"):
            top.plot(x, rows[name].to_numpy(float), "o", color=colour, alpha=0.35, markersize=5,
                     markerfacecolor="none", label=f"all three moduli, slope {slope:g} rad" if name == "eig1_abs" else None)
        top.plot(x, rows["speed_mode"].to_numpy(float), "o-", color=colour, markersize=3.5,
                 label=f"speed mode, slope {slope:g} rad")
        top.plot(x, rows["totter_mode"].to_numpy(float), "s--", color=colour, markersize=3,
                 label=f"totter mode, slope {slope:g} rad")
        cross = mode_crossing(part)
        if cross is not None:
            top.axvline(cross, color=colour, linestyle=":", linewidth=1.2)
            top.annotate(f"modes cross\nR/l = {cross:.3f}", (cross, 0.03), xytext=(4, 0),
                         textcoords="offset points", color=colour, fontsize=8)
        last, beyond = branch_end(part)
        if last is not None and beyond is not None:
            y_last = float(rows["speed_mode"].to_numpy(float)[-1])
            top.plot([last], [y_last], "x", color=colour, markersize=10, markeredgewidth=2)
            top.text(last, 0.62 - 0.09 * k, f"branch ends\nbetween R/l {last:.2f} and {beyond:.2f}",
                     color=colour, fontsize=8, ha="right")
        if len(rows) and rows["basin_low"].notna().any():
            width = rows["basin_high"].to_numpy(float) - rows["basin_low"].to_numpy(float)
            bottom.plot(x, width, "o-", color=colour, markersize=3.5, label=f"passive walker, slope {slope:g} rad")
    controlled = controlled_delta2(others)
    if controlled is not None:
        x, d2, leg = controlled
        keep = x <= 1.0
        top.plot(x[keep], d2[keep], "-", color="black", linewidth=1.8,
                 label=f"controlled biped δ²\n(step 0.24 rad, l = {leg:g} m)")
    basin = controlled_basin(others)
    if basin is not None:
        x, low, high = basin
        keep = np.isfinite(high - low)
        bottom.plot(x[keep], (high - low)[keep], "-", color="black", linewidth=1.8,
                    label="controlled biped,\n√(ξ_max/ξ_c) − √(ξ_min/ξ_c)")
    top.axhline(1.0, color="grey", linewidth=0.8)
    top.set_ylabel("eigenvalue modulus [-]")
    top.set_ylim(0.0, 1.05)
    top.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    bottom.set_xlabel("foot radius / leg length, R/l [-]")
    bottom.set_ylabel("basin width in speed scale s [-]")
    bottom.set_yscale("log")
    bottom.yaxis.set_major_locator(FixedLocator([0.1, 0.2, 0.5, 1.0, 2.0, 5.0]))
    bottom.yaxis.set_major_formatter(FormatStrFormatter("%g"))
    bottom.yaxis.set_minor_formatter(NullFormatter())
    bottom.set_xlim(0.0, 1.0)
    if bottom.lines:
        bottom.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    else:
        no_data(bottom, "no basin computed")
    return fig


def passive_summary(frame: pd.DataFrame) -> list[dict]:
    """Per slope: crossing, branch end, speed mode near R/l = 0, 0.5, 0.8 (the closest row with a gait)."""
    out = []
    for slope, part in _by_slope(frame):
        rows = part[part["gait_found"].fillna(False).astype(bool)]
        last, beyond = branch_end(part)
        entry = {"slope": slope, "crossing": mode_crossing(part), "last": last, "beyond": beyond, "speed": {}}
        for at in (0.0, 0.5, 0.8):
            if len(rows):
                i = int(np.argmin(np.abs(rows["radius_ratio"].to_numpy(float) - at)))
                speed, totter = float(rows["speed_mode"].iloc[i]), float(rows["totter_mode"].iloc[i])
                third = float(rows[["eig1_abs", "eig2_abs", "eig3_abs"]].iloc[i].sum()) - speed - totter
                paired = abs(speed - totter) <= PAIR_TOL * max(speed, 1e-300)
                entry["speed"][at] = (float(rows["radius_ratio"].iloc[i]), speed, third if paired else None)
        out.append(entry)
    return out


def _describe(entry: dict) -> str:
    cross = entry["crossing"]
    crossing = (f"the rising and falling modes cross at R/l = {cross:.3f}" if cross is not None
                else "no crossing on the branch (the speed mode is the largest from R = 0)")
    speeds = ", ".join(f"{v:.3f} at R/l = {r:.2f}" + (
        f" (a complex pair's modulus; the third, real eigenvalue {third:.3f})" if third is not None else "")
        for r, v, third in entry["speed"].values())
    end = (f"the gait branch ends between R/l = {entry['last']:.2f} and {entry['beyond']:.2f} (the rows beyond have no passive gait: the branch's end, not failed points)"
           if entry["beyond"] is not None else "the branch reaches the last radius swept")
    return f"slope {entry['slope']:g} rad: {crossing}; speed mode {speeds}; {end}"


@FIGURES.expected_outcome(generic=True)
def passive_expected(tables: Mapping[str, pd.DataFrame], manifest: Mapping) -> set[int]:
    """The points past the end of a slope's gait branch (``no_gait``): where the passive gait stops
    existing, the branch end the figure marks and the caption states, not failed points."""
    frame = _passive(tables)
    if "point" not in frame or "status" not in frame:
        return set()
    out: set[int] = set()
    for _, part in _by_slope(frame):
        last, _ = branch_end(part)
        beyond = part[(part["status"].astype(str) == "no_gait")
                      & (part["radius_ratio"].astype(float) > (last if last is not None else -np.inf))]
        out |= {int(p) for p in beyond["point"]}
    return out


@FIGURES.caption("passive", generic=True)
def passive_finding(tables: Mapping[str, pd.DataFrame], manifest: Mapping, others: Sequence = ()) -> str:
    """Caption: crossing radius, speed mode at R/l = 0, 0.5, 0.8 and the branch end, per slope."""
    parts = [_describe(e) for e in passive_summary(_passive(tables))]
    controlled = controlled_delta2(others)
    if controlled is not None:
        x, d2, _ = controlled
        up, n = monotone_share(x, d2, lo=0.0, hi=1.0, rising=True)
        parts.append(f"controlled δ² rises at {up} of {n} steps over R/l in [0, 1]")
    return ". ".join(parts) + "."


# --- claims (§6.2, §6.3) ---------------------------------------------------------------------------

def _passive_table(data: Sequence):
    return find_table(data, "passive", studies=("passive",), valid_only=False)


def _steepest_slope(frame: pd.DataFrame) -> pd.DataFrame:
    slopes = frame["slope"].astype(float)
    return frame[np.isclose(slopes, slopes.max())].sort_values("radius_ratio")


def speed_mode_claim(data: Sequence):
    """McGeer: the speed mode rises to 1 as R -> l; the paper: delta^2 agrees with it."""
    found = _passive_table(data)
    if found is None:
        return None
    rows = _steepest_slope(ok_rows(found[0]))
    x, speed = rows["radius_ratio"].to_numpy(float), rows["speed_mode"].to_numpy(float)
    if len(x) < 3:
        return None
    up, n = monotone_share(x, speed, rising=True)
    cross = mode_crossing(rows)
    beyond = x >= (cross if cross is not None else 0.0)
    up_beyond, n_beyond = monotone_share(x[beyond], speed[beyond], rising=True)
    slope = float(rows["slope"].iloc[0])
    text = (f"passive, slope {slope:g}: speed mode {speed[0]:.3f} at R/l = {x[0]:.2f}, {speed[-1]:.3f} at the last "
            f"gait swept (R/l = {x[-1]:.2f}); rises at {up} of {n} steps ({up_beyond} of {n_beyond} beyond the crossing)")
    with_d2 = True
    stability = find_table(data, "stability", keys=("fig08", "fig09"), studies=("stability",))
    if stability is not None:
        frame, manifest = stability
        if "step_angle" in frame:
            angles = frame["step_angle"].astype(float)
            frame = frame[np.isclose(angles, angles.iloc[(angles - BIPED_STEP_ANGLE).abs().argmin()])]
        rx = frame["radius"].to_numpy(float) / leg_length(manifest)
        d2_up, d2_n = monotone_share(rx, frame["delta2"].to_numpy(float), lo=0.0, hi=1.0, rising=True)
        text += f"; controlled δ² rises at {d2_up} of {d2_n} steps over R/l in [0, 1]"
        with_d2 = d2_up == d2_n
    # yes: rises at every step and gets within 0.05 of 1 (and delta^2 rises too); partly: rises at
    # every step beyond the crossing (below it the best-aligned eigenvector is a complex pair's,
    # docs D64) and ends above 0.9
    holds = ("yes" if up == n and speed[-1] > 0.95 and with_d2 else
             "partly" if up_beyond == n_beyond and speed[-1] > 0.9 else "no")
    return text, holds


def crossing_claim(data: Sequence):
    """Wisse: the rising speed and falling totter modes cross (14 % of l); the crossing moves with the slope."""
    found = _passive_table(data)
    if found is None:
        return None
    summary = passive_summary(found[0])
    if len(summary) < 2:
        return None
    texts = [f"slope {e['slope']:g}: " + (f"R/l = {e['crossing']:.3f}" if e["crossing"] is not None else "none on the branch")
             for e in summary]
    values = [e["crossing"] for e in summary]
    moves = (None in values and any(v is not None for v in values)) or (
        None not in values and max(values) - min(values) > 0.02)
    near_wisse = any(v is not None and abs(v - 0.14) <= 0.04 for v in values)
    holds = "yes" if moves and near_wisse else "partly" if moves else "no"
    return "crossing " + "; ".join(texts), holds


def basin_claim(data: Sequence):
    """Both basins widen with R (Wisse for passive walking, Fig. 10 for the controlled biped)."""
    found = _passive_table(data)
    if found is None:
        return None
    rows = _steepest_slope(ok_rows(found[0]))
    rows = rows[rows["basin_low"].notna()]
    if len(rows) < 3:
        return None
    x = rows["radius_ratio"].to_numpy(float)
    width = rows["basin_high"].to_numpy(float) - rows["basin_low"].to_numpy(float)
    up, n = monotone_share(x, width, rising=True)
    low_down, n_low = monotone_share(x, rows["basin_low"].to_numpy(float), rising=False)
    text = (f"passive (slope {float(rows['slope'].iloc[0]):g}): width {width[0]:.3f} at R/l = {x[0]:.2f}, "
            f"{width[-1]:.3f} at {x[-1]:.2f}, grows at {up} of {n} steps; lower edge falls at {low_down} of {n_low}")
    controlled_grows = True
    basin = find_table(data, "basin", keys=("fig10",), studies=("basin",))
    if basin is not None:
        frame = basin[0].sort_values("radius")
        xi_c = frame["xi_c"].astype(float).to_numpy()
        span = np.sqrt(frame["xi_max"].astype(float).to_numpy() / xi_c) - np.sqrt(frame["xi_min"].astype(float).to_numpy() / xi_c)
        c_up, c_n = monotone_share(frame["radius"].to_numpy(float), span, rising=True)
        text += f"; controlled (speed scale): {span[0]:.2f} to {span[-1]:.2f}, grows at {c_up} of {c_n} steps"
        controlled_grows = c_up == c_n
    # yes: both widths grow at every radius; partly: the passive one is wider at the end than at R = 0
    holds = "yes" if up == n and controlled_grows else "partly" if width[-1] > width[0] else "no"
    return text, holds
