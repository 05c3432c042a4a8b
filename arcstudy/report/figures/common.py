"""Helpers shared by the figure modules of several study kinds: the stability table, the
lines of a sweep over several coordinates, the stick diagrams' and time series' rows."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd

from ..findings import join_words
from ..plotting import failed_handle, line_colours, mark_failed
from ..tables import find_column, ok_rows, sweep_axes, unit_of


# --------------------------------------------------------------------------------------------------
# shared by the stability figures

def stability_table(tables: Mapping[str, pd.DataFrame]) -> pd.DataFrame:
    """The stability study's table (``tables["stability"]``, else the only table)."""
    if "stability" in tables:
        return tables["stability"]
    if len(tables) == 1:
        return next(iter(tables.values()))
    raise KeyError(f"no 'stability' table among {sorted(tables)}")


def groups_by(table: pd.DataFrame, by: str | None) -> list[tuple[float | None, pd.DataFrame]]:
    """Rows grouped by the value of ``by`` (rounded, so 0.24 and 0.24000000001 group together)."""
    if by is None:
        return [(None, table)]
    keys = table[by].astype(float).round(9)
    return [(float(k), rows) for k, rows in table.groupby(keys, sort=True)]


def radius_limits(radii: pd.Series) -> tuple[float, float]:
    """The x limits of a figure against the foot radius: the swept range with 2 % to spare [m]."""
    lo, hi = float(np.nanmin(radii)), float(np.nanmax(radii))
    pad = 0.02 * (hi - lo if hi > lo else 1.0)
    return lo - pad, hi + pad


def crossing_text(values: list[float], unit: str = "m") -> str:
    return join_words([f"{v:.2f}" for v in values]) + f" {unit}"


def fmt(value: float) -> str:
    return f"{value:.2f}" if abs(value) >= 0.01 or value == 0 else f"{value:.2g}"


# --------------------------------------------------------------------------------------------------
# generic: any stability sweep

#: At most this many lines (combinations of the other sweep coordinates, evenly picked).
MAX_LINES = 8


def generic_axes(table: pd.DataFrame, manifest: Mapping) -> tuple[str, list[str]]:
    """The x axis of a generic figure and the other swept coordinates (one line per combination).

    x is the foot radius when it is swept (what every study here is about), else the coordinate
    with the most values; the others, outermost first, label the lines.
    """
    axes = sweep_axes(table, manifest)
    if not axes:
        return find_column(table, "radius") or table.columns[0], []
    x = "radius" if "radius" in axes else max(axes, key=lambda a: table[a].nunique(dropna=True))
    return x, [a for a in axes if a != x]


def coordinate_name(name: str) -> str:
    """``"torso.mass"`` -> ``"torso mass"``."""
    return name.replace("_", " ").replace(".", " ")


def line_label(others: list[str], values: tuple, names: bool = True) -> str | None:
    """``"leg length 0.7 m, torso mass 10 kg"`` (``names=False``: ``"0.7 m, 10 kg"``, for a legend
    whose header names the coordinates) for one combination of the other coordinates."""
    if not others:
        return None
    parts = []
    for name, value in zip(others, values):
        unit = unit_of(name)
        parts.append((f"{coordinate_name(name)} " if names else "") + f"{value:.3g}"
                     + (f" {unit}" if unit not in (None, "-") else ""))
    return ", ".join(parts)


def line_groups(table: pd.DataFrame, others: list[str], limit: int | None = MAX_LINES, names: bool = True
                 ) -> tuple[list[tuple[str | None, pd.DataFrame]], int]:
    """The rows of each combination of the other coordinates (rounded, so 0.24 and 0.24000000001
    are one value) with its label, at most ``limit`` of them evenly picked, and how many
    combinations there are."""
    if not others:
        return [(None, table)], 1
    keys = [table[name].astype(float).round(9) for name in others]
    groups = [(line_label(others, key if isinstance(key, tuple) else (key,), names), rows)
              for key, rows in table.groupby(keys, sort=True)]
    total = len(groups)
    if limit is not None and total > limit:
        groups = [groups[i] for i in np.linspace(0, total - 1, limit).round().astype(int)]
    return groups, total


#: Line styles of a second coordinate's values (with colour for the first).
LINE_STYLES = ("-", "--", ":", "-.")


def line_styles(groups: list[pd.DataFrame], others: list[str]) -> list[tuple]:
    """(colour, line style) per line: with two other coordinates, the second of at most four values,
    the colour says the first coordinate's value and the style the second's, so that the lines of
    one leg length look alike; else one colour per line, solid."""
    if len(others) == 2:
        first = sorted({round(float(rows[others[0]].iloc[0]), 9) for rows in groups})
        second = sorted({round(float(rows[others[1]].iloc[0]), 9) for rows in groups})
        if len(second) <= len(LINE_STYLES):
            colours = line_colours(len(first))
            return [(colours[first.index(round(float(rows[others[0]].iloc[0]), 9))],
                     LINE_STYLES[second.index(round(float(rows[others[1]].iloc[0]), 9))]) for rows in groups]
    return [(colour, "-") for colour in line_colours(len(groups))]


STICK_FRAMES = 8
#: Most samples drawn per line of a long time series (evenly strided; keeps the SVG small).
MAX_LINE_SAMPLES = 3000
#: Table 2 of the paper: torso angle at impact [rad] per foot radius [m], chosen so that every


def table_named(tables: Mapping[str, pd.DataFrame], name: str) -> pd.DataFrame:
    """``tables[name]``, with an error that lists the tables there are."""
    if name in tables:
        return tables[name]
    raise KeyError(f"no {name!r} table among {sorted(tables)}")


def points_near(frame: pd.DataFrame, targets) -> list[tuple[int, float]]:
    """``(point, radius)`` of the points whose radius is nearest each target, without repeats."""
    radius = find_column(frame, "radius")
    pairs = frame[["point", radius]].drop_duplicates("point")
    chosen: list[tuple[int, float]] = []
    for target in targets:
        if pairs.empty:
            break
        k = (pairs[radius].astype(float) - target).abs().idxmin()
        point, r = int(pairs.loc[k, "point"]), float(pairs.loc[k, radius])
        if point not in [c[0] for c in chosen]:
            chosen.append((point, r))
    return sorted(chosen, key=lambda c: c[1])


def stride(n: int, limit: int = MAX_LINE_SAMPLES) -> slice:
    return slice(None, None, max(1, int(np.ceil(n / limit))))


def status_of(frame: pd.DataFrame, point: int) -> str:
    status = find_column(frame, "status")
    if status is None:
        return "ok"
    values = frame.loc[frame["point"] == point, status].astype(str)
    bad = values[values != "ok"]
    return str(bad.iloc[0]) if len(bad) else "ok"


_ORDINALS = ("first", "second", "third", "fourth", "fifth", "sixth", "seventh", "eighth", "ninth", "tenth")


def step_words(step: int) -> str:
    """The tables number steps from 0: step 1 is ``"the second step"`` (``"step 12"`` past ten)."""
    return f"the {_ORDINALS[step]} step" if 0 <= step < len(_ORDINALS) else f"step {step + 1}"


def step_of(rows: pd.DataFrame, preferred: int = 1) -> int:
    steps = np.unique(rows["step"].astype(int))
    return preferred if preferred in steps else int(steps.min())


def q_columns(rows: pd.DataFrame) -> np.ndarray:
    return rows[[f"q_{n}" for n in ("l1", "l2", "th1", "th2", "th3")]].to_numpy(float)


def frame_rows(rows: pd.DataFrame, n: int = STICK_FRAMES) -> pd.DataFrame:
    """``n`` rows evenly spaced in time over the rows' span (nearest samples, no repeats)."""
    t = rows["t"].to_numpy(float)
    wanted = np.linspace(t.min(), t.max(), n)
    index = np.unique([int(np.argmin(np.abs(t - w))) for w in wanted])
    return rows.iloc[index]


def fmt_list(values, digits: int = 2, unit: str = "") -> str:
    text = join_words([f"{v:.{digits}f}" for v in values])
    return f"{text} {unit}".rstrip()


def mark_failed_radii(ax, table: pd.DataFrame) -> list:
    """Crosses at the radii whose point failed (a gap in the curves is otherwise silent); their
    legend handle, or none."""
    failed = table.drop(ok_rows(table).index) if table is not None and "radius" in table else pd.DataFrame()
    if failed.empty:
        return []
    mark_failed(ax, failed["radius"])
    return [failed_handle()]
