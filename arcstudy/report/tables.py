"""Reading a study's tables for the report: columns by name, units, valid rows, sweep axes.

The studies name their columns ``"name [unit]"`` (``"radius [m]"``) or just ``"name"`` for
dimensionless quantities and strings (``"delta2"``, ``"case"``). The report looks columns up by the
bare name so that a study may add or change a unit suffix without breaking a figure.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd

_UNIT_SUFFIX = re.compile(r"^\s*(?P<name>.*?)\s*\[(?P<unit>[^\]]*)\]\s*$")

#: Pseudo-potential V, xi = sigma^2 / 2 and its fixed point share this unit (sigma in kg m^2 s^-1).
XI_UNIT = "(kg m² s⁻¹)²"
XI_UNIT_TEX = r"(kg m$^2$ s$^{-1}$)$^2$"

#: Axis labels (matplotlib mathtext) for the quantities the studies write; unit always included.
LABELS: dict[str, str] = {
    "radius": r"foot radius $R$ [m]",
    "step_angle": r"step angle $h_1(\theta_{3f})$ [rad]",
    "torso_angle": r"torso angle at impact [rad]",
    "leg_length": r"leg length at impact $l$ [m]",
    "delta_ss": r"$\delta_{ss}$ [-]",
    "delta_sigma": r"$\delta_{\sigma}$ [-]",
    "delta2": r"$\delta^2=\delta_{ss}^2\,\delta_{\sigma}^2$ [-]",
    "delta2_minus_1": r"$\delta^2-1$ [-]",
    "V": r"$V(\theta_{3f})$ " + f"[{XI_UNIT_TEX}]",
    "xi_c": r"$\xi_c(\theta_{3f})$ " + f"[{XI_UNIT_TEX}]",
    "xi_min": r"$\xi_{min}$ " + f"[{XI_UNIT_TEX}]",
    "xi_max": r"$\xi_{max}$ " + f"[{XI_UNIT_TEX}]",
}

#: Units of the sweepable parameters, for coordinate columns the sweep writes without a unit suffix
#: (its columns are the sweep keys: ``radius``, ``torso.mass`` …). ``"-"`` = dimensionless.
PARAMETER_UNITS: dict[str, str] = {
    "radius": "m", "leg_length": "m", "gravity": "m s⁻²",
    **{f"{link}.mass": "kg" for link in ("torso", "thigh", "shank")},
    **{f"{link}.inertia": "kg m²" for link in ("torso", "thigh", "shank")},
    **{f"{link}.com": "m" for link in ("torso", "thigh", "shank")},
    "step_angle": "rad", "torso_angle": "rad", "stance_extension": "m", "swing_retraction": "m",
    "torso_mid_ratio": "-", "friction": "-",
    "delta_ss": "-", "delta_sigma": "-", "delta2": "-", "delta_th3": "-",
    "V": XI_UNIT, "xi_c": XI_UNIT, "xi_min": XI_UNIT, "xi_max": XI_UNIT,
}

#: Short names for legends and captions (plain text, no unit).
SYMBOLS: dict[str, str] = {
    "radius": "R",
    "step_angle": "step angle",
    "torso_angle": "torso angle",
    "leg_length": "l",
}

#: Columns that are results, never sweep coordinates.
RESULT_COLUMNS = frozenset(
    {"point", "delta_ss", "delta_sigma", "delta2", "V", "xi_c", "xi_min", "xi_max", "case",
     "status", "error", "delta_th3"}
)


def split_unit(column: str) -> tuple[str, str | None]:
    """``"radius [m]"`` -> ``("radius", "m")``; ``"delta2"`` -> ``("delta2", None)``."""
    match = _UNIT_SUFFIX.match(column)
    if match:
        return match["name"], match["unit"]
    return column.strip(), None


def find_column(table: pd.DataFrame, name: str) -> str | None:
    """The column of ``table`` whose bare name is ``name`` (unit suffix ignored), or None."""
    for column in table.columns:
        if split_unit(str(column))[0] == name:
            return column
    return None


def column(table: pd.DataFrame, name: str) -> pd.Series:
    """The column named ``name`` (with or without its unit suffix).

    Raises
    ------
    KeyError
        Naming the missing column and the columns the table has.
    """
    found = find_column(table, name)
    if found is None:
        raise KeyError(f"table has no column {name!r} (columns: {list(table.columns)})")
    return table[found]


def unit_of(table_column: str) -> str | None:
    """The unit of a column: its ``[unit]`` suffix, else the known unit of the parameter, else None."""
    name, unit = split_unit(table_column)
    return unit if unit is not None else PARAMETER_UNITS.get(name.removeprefix("robot.").removeprefix("gait."))


def axis_label(table_column: str) -> str:
    """An axis label with its unit: the known label, else the column name and its unit.

    A column whose unit is unknown gets ``[?]`` rather than a guess.
    """
    name, _ = split_unit(table_column)
    if name in LABELS:
        return LABELS[name]
    unit = unit_of(table_column)
    return f"{name.replace('_', ' ')} [{unit if unit is not None else '?'}]"


def ok_rows(table: pd.DataFrame) -> pd.DataFrame:
    """Rows whose ``status`` is ``"ok"`` (all rows if the table has no status column)."""
    status = find_column(table, "status")
    if status is None:
        return table
    return table[table[status].astype(str) == "ok"]


def failure_counts(table: pd.DataFrame) -> dict[str, int]:
    """Number of rows per failure status (statuses other than ``"ok"``), most frequent first."""
    status = find_column(table, "status")
    if status is None:
        return {}
    failed = table[table[status].astype(str) != "ok"][status].astype(str)
    return {str(k): int(v) for k, v in failed.value_counts().items()}


def first_error(table: pd.DataFrame, status: str) -> str | None:
    """The first non-empty ``error`` (else ``reason``) message of the rows with this ``status``."""
    status_column = find_column(table, "status")
    if status_column is None:
        return None
    rows = table[table[status_column].astype(str) == status]
    for name in ("error", "reason"):
        column = find_column(table, name)
        if column is None:
            continue
        for message in rows[column]:
            if isinstance(message, str) and message.strip():
                return message.strip()
    return None


def sweep_axes(table: pd.DataFrame, config: Mapping | None = None) -> list[str]:
    """The table columns that are sweep coordinates, outermost first.

    Taken from the config's sweep section when it names them (``config["sweep"]`` as a mapping
    ``name -> values`` or a list of names, or ``config["sweep"]["axes"]``); otherwise inferred: the
    columns that are not results, are numeric and take more than one value, in table order.
    """
    names: Sequence[str] = ()
    sweep = (config or {}).get("sweep")
    if isinstance(sweep, Mapping):
        axes = sweep.get("axes", sweep)
        names = list(axes.keys()) if isinstance(axes, Mapping) else list(axes or ())
    elif isinstance(sweep, (list, tuple)):
        names = [a if isinstance(a, str) else a.get("name", "") for a in sweep]
    from_config = [find_column(table, str(n)) for n in names]
    from_config = [c for c in from_config if c is not None and table[c].nunique(dropna=True) > 1]
    if from_config:
        return from_config
    return [
        c for c in table.columns
        if split_unit(str(c))[0] not in RESULT_COLUMNS
        and pd.api.types.is_numeric_dtype(table[c])
        and table[c].nunique(dropna=True) > 1
    ]


def config_value(manifest: Mapping, section: str, key: str):
    """``manifest["config"][section][key]``, or None where any level is missing."""
    config = manifest.get("config")
    part = config.get(section) if isinstance(config, Mapping) else None
    return part.get(key) if isinstance(part, Mapping) else None


def leg_length(manifest: Mapping, default: float = 0.8) -> float:
    """Leg length at impact [m] from the resolved config (``robot.leg_length``), else ``default``."""
    config = manifest.get("config") or {}
    for section in ("robot", "gait"):
        value = (config.get(section) or {}).get("leg_length") if isinstance(config, Mapping) else None
        if value is not None:
            try:
                return float(value)
            except (TypeError, ValueError):
                pass
    return default


def sorted_valid(x: pd.Series, y: pd.Series) -> tuple[np.ndarray, np.ndarray]:
    """``(x, y)`` as float arrays sorted by x, without rows where either is NaN."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    keep = np.isfinite(x) & np.isfinite(y)
    order = np.argsort(x[keep], kind="stable")
    return x[keep][order], y[keep][order]
