"""Numbers the captions quote, computed from the tables: level crossings, case intervals, failures.

Pure functions of arrays and DataFrames; no plotting here, so the captions can be tested alone.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from .tables import failure_counts, first_error


def crossings(x: Sequence[float], y: Sequence[float], level: float = 0.0) -> list[float]:
    """Abscissae where ``y`` crosses ``level``, by linear interpolation between samples.

    Parameters
    ----------
    x, y : sequence of float
        Samples of a curve; NaN pairs are dropped and the rest sorted by ``x``.
    level : float
        The level to cross (1 for delta^2, 0 for V).

    Returns
    -------
    list of float
        Increasing crossing abscissae. A sample lying exactly on the level counts once, and a curve
        that touches the level without changing side does not count (so a run of exact hits
        followed by a return to the same side is not a crossing).
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float) - level
    keep = np.isfinite(x) & np.isfinite(y)
    order = np.argsort(x[keep], kind="stable")
    x, y = x[keep][order], y[keep][order]
    found: list[float] = []
    side_x, side = None, 0.0  # last sample off the level, and its sign
    for i in range(len(x)):
        sign = np.sign(y[i])
        if sign == 0:
            continue
        if side != 0 and sign != side:
            j = i - 1
            if y[j] == 0:
                # Exact hits between side_x and x[i]: report the middle of the zero run.
                zeros = x[(x > side_x) & (x < x[i]) & (y == 0)]
                found.append(float(0.5 * (zeros[0] + zeros[-1])))
            else:
                found.append(float(x[j] - y[j] * (x[i] - x[j]) / (y[i] - y[j])))
        side, side_x = sign, x[i]
    return found


def case_intervals(x: Sequence[float], cases: Sequence[str]) -> list[tuple[str, float, float]]:
    """Runs of equal case along ``x``, as ``(case, first x, last x)``, in increasing x.

    Samples with a missing case (NaN / None) break a run and are not reported.
    """
    frame = pd.DataFrame({"x": np.asarray(x, dtype=float), "case": list(cases)})
    frame = frame[np.isfinite(frame["x"])].sort_values("x", kind="stable")
    runs: list[tuple[str, float, float]] = []
    for value, case in zip(frame["x"], frame["case"]):
        if not isinstance(case, str):
            runs.append(("", value, value))
            continue
        if runs and runs[-1][0] == case:
            runs[-1] = (case, runs[-1][1], value)
        else:
            runs.append((case, value, value))
    return [run for run in runs if run[0]]


def case_counts(cases: Sequence[str]) -> dict[str, int]:
    """Number of points per case, in the order stable, neutral, unstable, no_cycle, then others."""
    counts = pd.Series([c for c in cases if isinstance(c, str)], dtype=object).value_counts()
    order = [c for c in CASE_ORDER if c in counts.index] + sorted(set(counts.index) - set(CASE_ORDER))
    return {c: int(counts[c]) for c in order}


CASE_ORDER = ("stable", "neutral", "unstable", "no_cycle")
CASE_WORDS = {"stable": "stable", "neutral": "neutral", "unstable": "unstable", "no_cycle": "no cycle"}


def describe_counts(counts: dict[str, int]) -> str:
    """``{"stable": 3, "no_cycle": 1}`` -> ``"3 stable, 1 no cycle"``."""
    return ", ".join(f"{n} {CASE_WORDS.get(c, c.replace('_', ' '))}" for c, n in counts.items())


def describe_interval(name: str, lo: float, hi: float, unit: str, digits: int = 2) -> str:
    """``"R = 0.80 m"`` for a single point, ``"R from 0.00 to 0.75 m"`` for a run."""
    if np.isclose(lo, hi):
        return f"{name} = {lo:.{digits}f} {unit}"
    return f"{name} from {lo:.{digits}f} to {hi:.{digits}f} {unit}"


def value_span(lo: float, hi: float, spec: str = ".3g", unit: str = "") -> str:
    """``"0.18 to 0.36 m/s"``, or one value, ``"16.27"``, when both ends print the same: a range
    never reads "16.27 to 16.27"."""
    first, last = format(float(lo), spec), format(float(hi), spec)
    text = first if first == last else f"{first} to {last}"
    return f"{text} {unit}".rstrip()


def join_words(items: Sequence[str]) -> str:
    """``["a", "b", "c"]`` -> ``"a, b and c"``."""
    items = list(items)
    if len(items) <= 1:
        return "".join(items)
    return ", ".join(items[:-1]) + " and " + items[-1]


#: Per table, statuses that are a result, not a failure: a required MFPT that no gait of a radius
#: reaches is the front's answer at that radius (``optimize_front``), not a point that broke.
RESULT_STATUSES = {"optimize_front": frozenset({"infeasible"})}


def failure_sentence(table: pd.DataFrame, what: str = "points") -> str:
    """How many rows failed and why, e.g. ``"1 of 84 points failed (impact_inadmissible: ...)."``.

    Returns an empty string when nothing failed.
    """
    if "point" in table.columns and table["point"].duplicated().any():
        table = table.drop_duplicates("point")  # several rows per point (steps): count points
    counts = failure_counts(table)
    if not counts:
        return ""
    reasons = []
    for status, n in counts.items():
        error = first_error(table, status)
        reasons.append(f"{n} {status}" + (f" — e.g. “{_shorten(error)}”" if error else ""))
    total = sum(counts.values())
    return f"{total} of {len(table)} {what} failed ({'; '.join(reasons)})."


def _shorten(text: str, limit: int = 120) -> str:
    text = " ".join(text.split())
    return text if len(text) <= limit else text[: limit - 1] + "…"


# --------------------------------------------------------------------------------------------------
# per-step convergence, values at chosen abscissae, trends (Figs 10-12 and the claims table)

def step_ratio(xi: Sequence[float], xi_c: float | None = None, *, floor: float = 1e-9) -> tuple[float, int]:
    """Geometric-mean factor by which the deviation of ``xi`` shrinks (< 1) or grows (> 1) per step.

    Parameters
    ----------
    xi : sequence of float
        Pre-impact xi of successive steps [(kg m^2 s^-1)^2].
    xi_c : float, optional
        The cycle's value. Given (finite), deviations are ``xi_k - xi_c``; otherwise the successive
        differences ``xi_{k+1} - xi_k`` are used, which for the affine map ``xi_{k+1} = delta2 xi_k + V``
        scale by exactly ``delta2`` too, and need no reference value.
    floor : float
        Deviations below ``floor * max(1, |xi|)`` are round-off and are not used.

    Returns
    -------
    (ratio, pairs) : (float, int)
        The factor (NaN when fewer than one usable pair) and the number of step pairs used.
    """
    xi = np.asarray(xi, dtype=float)
    xi = xi[np.isfinite(xi)]
    if xi_c is not None and np.isfinite(xi_c):
        deviation = xi - float(xi_c)
    else:
        deviation = np.diff(xi)
    scale = floor * max(1.0, float(np.max(np.abs(xi))) if xi.size else 1.0)
    a, b = deviation[:-1], deviation[1:]
    keep = (np.abs(a) > scale) & (np.abs(b) > scale)
    if not keep.any():
        return float("nan"), 0
    logs = np.log(np.abs(b[keep]) / np.abs(a[keep]))
    return float(np.exp(np.mean(logs))), int(keep.sum())


#: |ratio - 1| below which a run is called neutral (deviation changes by < 0.5 % per step).
NEUTRAL_RATIO_TOL = 0.005


def ratio_word(ratio: float, tol: float = NEUTRAL_RATIO_TOL) -> str:
    """``"converging"``, ``"neutral"``, ``"diverging"`` or ``"not measured"`` for a per-step factor."""
    if not np.isfinite(ratio):
        return "not measured"
    if abs(ratio - 1.0) <= tol:
        return "neutral"
    return "converging" if ratio < 1.0 else "diverging"


def value_near(x: Sequence[float], y: Sequence[float], at: float, *, tol: float | None = None) -> tuple[float, float]:
    """``(x_k, y_k)`` of the finite sample nearest ``at``; ``(nan, nan)`` if none or none within ``tol``."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    keep = np.isfinite(x) & np.isfinite(y)
    if not keep.any():
        return float("nan"), float("nan")
    x, y = x[keep], y[keep]
    k = int(np.argmin(np.abs(x - at)))
    if tol is not None and abs(x[k] - at) > tol:
        return float("nan"), float("nan")
    return float(x[k]), float(y[k])


def monotone_share(x: Sequence[float], y: Sequence[float], *, lo: float = -np.inf, hi: float = np.inf,
                   rising: bool = True, tol: float = 0.0) -> tuple[int, int]:
    """How many successive steps of ``y`` (sorted by ``x`` within [lo, hi]) go the given way.

    Returns ``(n_that_way, n_steps)``; a step counts when ``dy > -tol`` (rising) or ``dy < tol``.
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    keep = np.isfinite(x) & np.isfinite(y) & (x >= lo - 1e-12) & (x <= hi + 1e-12)
    order = np.argsort(x[keep], kind="stable")
    dy = np.diff(y[keep][order])
    good = (dy > -tol) if rising else (dy < tol)
    return int(good.sum()), int(dy.size)


def run_convergence(xi: Sequence[float], xi_c: float | None = None) -> tuple[float, str]:
    """The per-step factor of a run (:func:`step_ratio`) and its word.

    A run with no cycle value whose xi never moves is ``"neutral (ξ stays where it starts)"``: the
    map's ``delta2 = 1, V = 0`` case, where every motion is cyclic.
    """
    ratio, _ = step_ratio(xi, xi_c)
    if np.isfinite(ratio):
        return ratio, ratio_word(ratio)
    values = np.asarray(xi, dtype=float)
    values = values[np.isfinite(values)]
    if (xi_c is None or not np.isfinite(xi_c)) and values.size >= 2:
        return ratio, "neutral (ξ stays where it starts)"
    return ratio, "not measured"
