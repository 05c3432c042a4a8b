"""The "paper vs arcstudy" table: each of the paper's claims, what the tool measures, and whether it holds.

Each claim looks up the table it needs among the result directories present, by the paper figures
a directory's config reproduces (``reproduces: [fig08]``) or else by its study kind, computes one number
or a short statement from it, and grades the claim:

* ``yes`` — the measurement agrees with the claim;
* ``partly`` — it agrees in part (some step angles, a weaker inequality, a looser tolerance);
* ``no`` — it contradicts the claim;
* ``not measured`` — no result directory has the table (or it has no valid rows);
* ``paper's robot only`` — the claim compares with numbers the paper computed for its own robot
  (Table 2's torso angles, eq. 59), and this report is about another robot.

The thresholds are in the claim functions, next to the number they grade, with the reason.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from .findings import crossings, monotone_share, run_convergence, value_near, value_span
from .lookup import Data, find_table
from .robots import is_paper_robot
from .tables import find_column, leg_length

NOT_MEASURED = "not measured"
#: The grade of a claim about the paper's own numbers when the report is about another robot.
PAPER_ROBOT_ONLY = "paper's robot only"
COLUMNS = ["claim", "paper", "arcstudy", "holds"]



@dataclass(frozen=True)
class Claim:
    """One claim of the paper and the function that checks it.

    ``check(data) -> (arcstudy text, holds)``, or None when nothing measures it.
    """

    claim: str
    paper: str
    check: Callable[[Data], "tuple[str, str] | None"]
    #: It compares with numbers the paper computed for its own robot; on another robot it is
    #: marked PAPER_ROBOT_ONLY, with ``other_robot(data)`` (or the check's text) as what was measured.
    paper_robot_only: bool = False
    other_robot: "Callable[[Data], str | None] | None" = None


def _col(frame: pd.DataFrame, name: str) -> pd.Series:
    found = find_column(frame, name)
    if found is None:
        raise KeyError(name)
    return frame[found].astype(float)


def _groups(frame: pd.DataFrame, name: str) -> list[tuple[float | None, pd.DataFrame]]:
    found = find_column(frame, name)
    if found is None:
        return [(None, frame)]
    return [(float(k), g) for k, g in frame.groupby(frame[found].astype(float).round(9))]


def _leg(frame: pd.DataFrame, manifest: Mapping) -> float:
    found = find_column(frame, "leg_length")
    if found is not None and frame[found].notna().any():
        return float(frame[found].astype(float).median())
    return leg_length(manifest)


def _stability(data: Data, prefer: Sequence[str] = ("fig08",)):
    return find_table(data, "stability", keys=prefer, studies=("stability",))


def _stability_leg(data: Data, needs: str | None = None):
    """(valid stability rows, manifest, leg length at impact [m]), or None without such a table."""
    found = _stability(data)
    if found is None or (needs is not None and find_column(found[0], needs) is None):
        return None
    return (*found, _leg(*found))


# --------------------------------------------------------------------------------------------------
# the claims

#: How far a swept radius may lie from the radius a claim names (0.75 m is half-way between
#: sweep points 0.1 m apart) [m].
NEAR = 0.06


def _table2(data: Data):
    found = find_table(data, "calibration", keys=("table02",), studies=("calibration",))
    if found is None:
        return None
    from .figures.calibration import calibration_comparison

    frame = calibration_comparison(found[0])
    diff = frame["difference [rad]"].abs().dropna()
    if diff.empty:
        return None
    worst = float(diff.max())
    k = frame.loc[diff.idxmax(), "radius [m]"]
    text = f"max |difference| {worst:.4f} rad (at R = {k:.2f} m) over {len(diff)} radii"
    # The paper prints 3 decimals: within 0.002 rad is agreement; within 0.01 rad (and the same
    # ordering) is the same trend with a robot whose illegible inertias were guessed.
    same_order = bool((np.diff(frame["torso angle found [rad]"].to_numpy(float)) > 0).all())
    holds = "yes" if worst <= 0.002 else "partly" if worst <= 0.01 and same_order else "no"
    return text, holds


def _table2_other_robot(data: Data):
    """Table 2 for another robot: its own calibrated torso angles (nothing to compare them with)."""
    found = find_table(data, "calibration", keys=("table02",), studies=("calibration",))
    if found is None:
        return None
    frame = found[0].sort_values("radius")
    r, torso = _col(frame, "radius"), _col(frame, "torso_angle")
    text = (f"this robot: {torso.iloc[0]:+.4f} rad at R = {r.iloc[0]:.2f} m to {torso.iloc[-1]:+.4f} at "
            f"R = {r.iloc[-1]:.2f} m over {len(frame)} radii")
    if "speed_target" in frame and frame["speed_target"].notna().any():
        text += f", calibrated to {float(frame['speed_target'].dropna().iloc[0]):.4g} m/s"
    return text


def _delta_sigma(data: Data):
    if (found := _stability_leg(data, needs="delta_sigma")) is None:
        return None
    frame, manifest, leg = found
    r, ds = _col(frame, "radius"), _col(frame, "delta_sigma")
    tol = 1e-6
    below, above = r < leg - tol, r > leg + tol
    at = (r - leg).abs() <= tol
    n_below, n_above = int((ds[below] < 1).sum()), int((ds[above] > 1).sum())
    text = (f"δ_σ < 1 at {n_below} of {int(below.sum())} points with R < l, > 1 at {n_above} of "
            f"{int(above.sum())} with R > l (l = {leg:.2f} m)")
    good = n_below == below.sum() and n_above == above.sum()
    if at.any():
        worst = float((ds[at] - 1).abs().max())
        text += f"; |δ_σ − 1| ≤ {worst:.1e} at R = l"
        good = good and worst < 1e-6
    return text, "yes" if good else "partly" if n_below + n_above >= 0.9 * (below.sum() + above.sum()) else "no"


#: How far the delta2 = 1 crossing may lie from the leg length for "near R = l" [m].
EDGE_TOLERANCE = 0.05


def _delta2_edge(data: Data):
    if (found := _stability_leg(data)) is None:
        return None
    frame, manifest, leg = found
    first, missing = [], []
    for value, rows in _groups(frame, "step_angle"):
        where = crossings(_col(rows, "radius"), _col(rows, "delta2"), 1.0)
        (first if where else missing).append((value, where[0] if where else np.nan))
    if not first:
        return f"δ² does not cross 1 for any of {len(missing)} step angles", "no"
    offsets = [c - leg for _, c in first]
    text = (f"δ² crosses 1 at R − l = {value_span(min(offsets), max(offsets), '+.3f', 'm')} for {len(first)} of "
            f"{len(first) + len(missing)} step angles (l = {leg:.2f} m)")
    near = all(abs(o) <= EDGE_TOLERANCE for o in offsets)
    holds = "yes" if near and not missing else "partly" if first else "no"
    return text, holds


def _above_edge(data: Data):
    found = _stability(data, prefer=("fig09", "fig08"))
    if found is None or find_column(found[0], "V") is None:
        return None
    frame, _ = found
    v_above, cases = [], []
    case_column = find_column(frame, "case")
    for _, rows in _groups(frame, "step_angle"):
        where = crossings(_col(rows, "radius"), _col(rows, "delta2"), 1.0)
        if not where:
            continue
        above = rows[_col(rows, "radius") > where[0]]
        v_above.append(_col(above, "V"))
        if case_column is not None:
            cases += list(above[case_column].astype(str))
    if not v_above:
        return "no point above a δ² = 1 crossing", "no"
    v = pd.concat(v_above).dropna()
    negative = int((v < 0).sum())
    counts = pd.Series(cases).value_counts() if cases else pd.Series(dtype=int)
    case_text = ", ".join(f"{k.replace('_', ' ')} {n}" for k, n in counts.items())
    text = (f"above the edge V < 0 at {negative} of {len(v)} points (V: {value_span(v.min(), v.max())})"
            + (f"; cases: {case_text}" if case_text else ""))
    holds = "yes" if negative == len(v) else "no" if negative == 0 else "partly"
    return text, holds


def _slower_convergence(data: Data):
    if (found := _stability_leg(data)) is None:
        return None
    frame, manifest, leg = found
    up = n = 0
    for _, rows in _groups(frame, "step_angle"):
        a, b = monotone_share(_col(rows, "radius"), _col(rows, "delta2"), lo=0.0, hi=leg, rising=True)
        up, n = up + a, n + b
    if not n:
        return None
    text = f"δ² rises at {up} of {n} steps in R over R = 0–{leg:.2f} m (all step angles)"
    return text, "yes" if up == n else "partly" if up >= 0.8 * n else "no"


def _simulated_convergence(data: Data):
    found = find_table(data, "simulation", keys=("fig11",), studies=(), valid_only=False)
    if found is None:
        return None
    frame, _ = found
    from .figures.simulation import FIG11_RADII

    words = []
    radius = find_column(frame, "radius")
    for target in FIG11_RADII:
        r, _ = value_near(frame[radius], frame[radius], target, tol=NEAR)
        if not np.isfinite(r):
            continue
        rows = frame[np.isclose(frame[radius].astype(float), r)].sort_values("step")
        xi_c = rows["xi_c"].astype(float).dropna() if "xi_c" in rows else pd.Series(dtype=float)
        ratio, word = run_convergence(rows["xi_sim"].to_numpy(float), float(xi_c.iloc[0]) if len(xi_c) else None)
        words.append((target, r, ratio, word))
    if not words:
        return None
    expected = {0.0: "converging", 0.5: "converging", 0.8: "neutral", 1.3: "diverging"}
    text = "; ".join(f"R = {r:.2f} m: ×{q:.4f}/step ({w})" if np.isfinite(q) else f"R = {r:.2f} m: {w}"
                     for _, r, q, w in words)
    right = sum(w.startswith(expected[t]) for t, _, _, w in words)
    return text, "yes" if right == len(words) == 4 else "partly" if right else "no"


def _trend(r: pd.Series, y: pd.Series, hi: float, rising: bool):
    """(R, y) nearest R = 0 and R = ``hi`` [m], and at how many of n steps of R in between y moves
    the claimed way; None when either end or every step is missing."""
    r0, y0 = value_near(r, y, 0.0, tol=NEAR)
    r1, y1 = value_near(r, y, hi, tol=NEAR)
    moved, n = monotone_share(r, y, lo=0.0, hi=hi, rising=rising)
    if not n or not np.isfinite(y0) or not np.isfinite(y1):
        return None
    return r0, y0, r1, y1, moved, n


def _basin(data: Data):
    found = find_table(data, "basin", keys=("fig10",), studies=("basin",))
    if found is None:
        return None
    from .figures.basin import basin_widths

    basin = basin_widths(found[0])
    if (trend := _trend(basin["radius"], basin["width"], 0.7, rising=True)) is None:
        return None
    r0, w0, r1, w1, up, n = trend
    text = f"width {w0:.3g} at R = {r0:.2f} m, {w1:.3g} at R = {r1:.2f} m; grows at {up} of {n} steps"
    return text, "yes" if up == n else "partly" if w1 > w0 else "no"


def _energy(data: Data):
    found = find_table(data, "energy", keys=("fig12",), studies=("energy",))
    if found is None:
        return None
    frame, _ = found
    if (trend := _trend(_col(frame, "radius"), _col(frame, "work_abs"), 0.75, rising=False)) is None:
        return None
    r0, w0, r1, w1, down, n = trend
    text = f"absolute work {w0:.3g} J at R = {r0:.2f} m, {w1:.3g} J at R = {r1:.2f} m; falls at {down} of {n} steps"
    return text, "yes" if down == n else "partly" if w1 < w0 else "no"


def _com_down(data: Data):
    found = find_table(data, "com", keys=("fig06", "fig05"), studies=("com",))
    if found is None:
        return None
    frame, _ = found
    vy = _col(frame, "vy_pre")
    down = int((vy < 0).sum())
    text = f"downward at {down} of {len(vy)} radii (ẏ_G⁻: {value_span(vy.min(), vy.max(), '.3f', 'm/s')})"
    return text, "yes" if down == len(vy) else "no" if down == 0 else "partly"


#: Zero-dynamics multiplier vs delta2 (absolute), and the largest modulus allowed for the others.
FLOQUET_MATCH = 1e-3
FLOQUET_SMALL = 0.1


def _floquet(data: Data):
    found = find_table(data, "floquet", keys=(), studies=("floquet",))
    if found is None:
        return None
    frame, _ = found
    zero = frame[frame["is_zero_dynamics"].astype(bool)]
    others = frame[~frame["is_zero_dynamics"].astype(bool)]
    if zero.empty:
        return "no multiplier labelled zero-dynamics", "no"
    mismatch = float((np.hypot(zero["real"] - zero["delta2"], zero["imag"])).max())
    largest = float(others["modulus"].max()) if len(others) else 0.0
    text = (f"|λ_zd − δ²| ≤ {mismatch:.1e} over {zero['radius'].nunique()} radii; other multipliers "
            f"|λ| ≤ {largest:.3g}")
    holds = ("yes" if mismatch <= FLOQUET_MATCH and largest <= FLOQUET_SMALL else
             "partly" if mismatch <= 10 * FLOQUET_MATCH or largest <= FLOQUET_SMALL else "no")
    return text, holds


def _passive_check(name: str):
    """The passive-walking check ``name`` of ``figures_passive`` (imported when it runs)."""
    def check(data: Data):
        from .figures import passive as figures_passive

        return getattr(figures_passive, name)(data)
    check.__name__ = name
    return check
# --- issue 11: the foot-radius decision with optimised gaits -------------------------------------
def _radius_choice(data: Data):
    """Recommended radius of the paper's robot with optimised gaits, against l/2 .. 3l/4."""
    from .figures.optimize import PAPER_BAND
    from .tables import ok_rows  # local: the module's import lines are rewritten by other branches

    candidates = [(m, t) for m, t in data if str(m.get("study", "")) == "optimize"
                  and "optimize" in t and len(ok_rows(t["optimize"])) >= 2]
    # the paper's robot on real ground first: the paper's robot, a finite friction
    candidates.sort(key=lambda mt: (not is_paper_robot(mt[0]),
                                    not np.isfinite(mt[1]["optimize"]["friction"].astype(float)).all()))
    if not candidates:
        return None
    manifest, tables = candidates[0]
    rows = ok_rows(tables["optimize"]).sort_values("radius")
    leg = _leg(rows, manifest)
    lo, hi = PAPER_BAND[0] * leg, PAPER_BAND[1] * leg
    mu = float(rows["friction"].iloc[0])
    decision = tables.get("decision")
    if decision is not None and len(decision) and decision["radius"].notna().any():
        # the study's decision table: the cheapest radius that meets each required MFPT
        chosen = decision.dropna(subset=["radius"]).sort_values("required_mfpt")
        text = (f"optimised gaits ({manifest.get('name', '')}, μ = {mu:g}), cheapest radius meeting each required "
                f"MFPT on σ = {1e3 * float(chosen['height_std'].iloc[0]):g} mm: "
                + ", ".join(f"N = {n:g}: R = {r:g} m" for n, r in zip(chosen["required_mfpt"], chosen["radius"])))
        inside = [r for r in chosen["radius"] if lo - 1e-9 <= r <= hi + 1e-9]
        holds = "yes" if len(inside) == len(chosen) else ("partly" if inside else "no")
        return text, holds
    scores = tables.get("radius_scores")
    if scores is None or scores.empty:
        return None
    best = float(scores.loc[scores["recommended"].astype(bool), "radius"].iloc[0])
    front = [float(r) for r in scores.loc[scores["pareto"].astype(bool), "radius"]]
    text = (f"optimised gaits ({manifest.get('name', '')}, μ = {mu:g}): lowest weighted score at R = {best:g} m "
            f"= {best / leg:.2f} l under weights {scores['weights'].iloc[0]}; Pareto radii "
            + ", ".join(f"{r:g}" for r in front) + " m")
    inside = [r for r in front if lo - 1e-9 <= r <= hi + 1e-9]
    holds = "yes" if lo - 1e-9 <= best <= hi + 1e-9 else ("partly" if inside else "no")
    return text, holds



CLAIMS: tuple[Claim, ...] = (
    Claim("Table 2: torso angle at impact giving ξ_c = 16.27",
          "−0.060 rad at R = 0 rising to +0.002 at R = 0.8 m", _table2,
          paper_robot_only=True, other_robot=_table2_other_robot),
    Claim("Impact ratio δ_σ against the leg length l (eqs. 54–56)",
          "δ_σ < 1 for R < l, = 1 at R = l, > 1 for R > l", _delta_sigma),
    Claim("Stability edge δ² = 1 at R = l for every step angle (Fig. 8)",
          "δ² reaches 1 at R = 0.8 m = l for step angles 0.04–0.40 rad", _delta2_edge),
    Claim("Above the edge the cycle is unstable, V < 0 (Fig. 9)",
          "V and δ² − 1 have opposite signs: unstable cycle for R > 0.8 m", _above_edge),
    Claim("Convergence slows as R grows (Fig. 8)",
          "δ² increases with R towards 1", _slower_convergence),
    Claim("Simulated runs: R = 0, 0.5 converge, 0.8 neutral, 1.3 diverges (Fig. 11)",
          "converging, converging slower, neutral, diverging", _simulated_convergence,
          paper_robot_only=True),  # its radii are placed around the paper's 0.8 m legs
    Claim("The basin of attraction widens with R over 0–0.7 m (Fig. 10)",
          "the larger the radius in the stable domain, the wider the basin", _basin),
    Claim("Energy per cyclic step falls with R over 0–0.75 m (Fig. 12)",
          "the larger the radius, the smaller the consumed energy", _energy),
    Claim("Pre-impact CoM vertical velocity is downward for every R (Fig. 6)",
          "always directed downward", _com_down),
    Claim("Zero-dynamics Floquet multiplier = δ², the others near 0",
          "the 'speed mode' is the zero dynamics; the others depend on the gains and are small", _floquet),
    Claim("Passive walking: the speed mode rises to 1 as R -> l, as δ² does (§6.2, McGeer)",
          "δ² agrees with McGeer's speed mode, whose eigenvalue comes to 1 as R approaches l",
          _passive_check("speed_mode_claim")),
    Claim("Passive walking: rising speed and falling totter modes cross, where depends on the slope (§6.2, Wisse)",
          "crossing at 14 % of the leg length, changing with the slope and the walker",
          _passive_check("crossing_claim")),
    Claim("Passive walking: the basin widens with R, as the controlled one does (§6.3, Wisse)",
          "the basin's dependence on R is analogous to passive dynamic walking",
          _passive_check("basin_claim")),
    Claim("A foot radius between a half and three quarters of l is the best compromise (§6.5)",
          "R in [l/2, 3l/4] trades energy against convergence and basin best", _radius_choice),
)


def claims_table(result_dirs_data: Iterable[tuple[Mapping, Mapping[str, pd.DataFrame]]],
                 claims: Sequence[Claim] = CLAIMS) -> pd.DataFrame:
    """The paper's claims against what the result directories present measure.

    Parameters
    ----------
    result_dirs_data : iterable of (manifest, tables)
        One pair per result directory: its parsed manifest and its tables by name.
    claims : sequence of Claim
        Defaults to :data:`CLAIMS`.

    Returns
    -------
    DataFrame
        Columns ``claim``, ``paper``, ``arcstudy`` (the measured number, as text) and ``holds``
        (``yes`` / ``no`` / ``partly`` / ``not measured``). A claim whose check fails on malformed
        data is reported as not measured, with the error as its text.
    """
    from .robots import report_robot

    data = [(m, t) for m, t in result_dirs_data]
    other_robot = not report_robot(m for m, _ in data).is_paper
    rows = []
    for claim in claims:
        try:
            result = claim.check(data)
            if other_robot and (claim.paper_robot_only or "eq. 59" in claim.claim):
                text = claim.other_robot(data) if claim.other_robot is not None else None
                text = text or (f"on this robot: {result[0]}" if result is not None else "—")
                result = (text, PAPER_ROBOT_ONLY)
        except (KeyError, ValueError, TypeError, IndexError) as error:
            result = (f"could not be computed: {type(error).__name__}: {error}", NOT_MEASURED)
        text, holds = result if result is not None else ("—", NOT_MEASURED)
        rows.append({"claim": claim.claim, "paper": claim.paper, "arcstudy": text, "holds": holds})
    return pd.DataFrame(rows, columns=COLUMNS)

