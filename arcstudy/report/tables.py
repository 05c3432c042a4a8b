"""Reading a study's tables for the report: columns by name, units and labels, valid rows, sweep axes.

The report reads only what the sweep writes: tables whose columns are declared (``arcstudy.declare``;
the built-in studies' in ``arcstudy.studies.tables``), named exactly as declared, with the sweep's
coordinates named by their sweep key (``radius``, ``torso.mass``). Units and axis labels come from
those declarations and from the parameters' (``arcstudy.model.params``), never from the column name.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from functools import lru_cache

import numpy as np
import pandas as pd

from ..declare import Column, pretty_unit
from ..model.params import GAIT, ROBOT
from ..studies import tables as declared
from ..sweep.registry import EXTRA_STUDIES_ENV, available_studies
from .manifest import robot_of, sweep_of

#: Pseudo-potential V, xi = sigma^2 / 2 and its fixed point share this unit (sigma in kg m^2 s^-1).
XI_UNIT = pretty_unit(declared.XI)
XI_UNIT_TEX = r"(kg m$^2$ s$^{-1}$)$^2$"

#: A quantity the report derives itself (Fig 9 plots it).
DELTA2_MINUS_1 = Column("delta2_minus_1", "float64", "-", "distance of delta^2 from the neutral 1", r"$\delta^2-1$")


def _catalog() -> dict[str, Column]:
    return _catalog_for(os.environ.get(EXTRA_STUDIES_ENV, ""))


@lru_cache(maxsize=4)
def _catalog_for(extra_studies: str) -> dict[str, Column]:
    """Every declared column by name: the parameters (by sweep key), then every study's tables.

    A name declared by several tables keeps its first declaration (the parameters', then the
    built-in studies' in the registry's order, then any registered study's).
    """
    columns: dict[str, Column] = {}
    for param in (*ROBOT, *GAIT):
        columns.setdefault(param.key, param.column())
    for spec in available_studies().values():
        for name in spec.table_names():
            table = spec.declaration(name)
            for column in (table.columns if table is not None else ()):
                columns.setdefault(column.name, column)
    columns.setdefault(DELTA2_MINUS_1.name, DELTA2_MINUS_1)
    return columns


#: Axis labels (matplotlib mathtext) of the declared quantities, unit always included.
LABELS: dict[str, str] = {name: column.label for name, column in _catalog().items()}

#: Short names for legends and captions (plain text, no unit).
SYMBOLS: dict[str, str] = {
    "radius": "R",
    "step_angle": "step angle",
    "torso_angle": "torso angle",
    "leg_length": "l",
}


def declared_column(name: str) -> Column | None:
    """The declaration of the column (or sweep coordinate) called ``name``, or None."""
    return _catalog().get(name)


def find_column(table: pd.DataFrame, name: str) -> str | None:
    """``name`` if ``table`` has that column, else None."""
    return name if name in table.columns else None


def column(table: pd.DataFrame, name: str) -> pd.Series:
    """The column named ``name``.

    Raises
    ------
    KeyError
        Naming the missing column and the columns the table has.
    """
    if name not in table.columns:
        raise KeyError(f"table has no column {name!r} (columns: {list(table.columns)})")
    return table[name]


def unit_of(name: str) -> str | None:
    """The declared unit of a column or sweep coordinate (superscripts for exponents), or None."""
    found = declared_column(name)
    return pretty_unit(found.unit) if found is not None else None


def axis_label(name: str) -> str:
    """The declared axis label of a column, with its unit; ``[?]`` for an undeclared one."""
    found = declared_column(name)
    return found.label if found is not None else f"{name.replace('_', ' ')} [?]"


class NoValidPoints(LookupError):
    """A caption has no valid row to describe: the report says "No valid points." instead."""


def valid_rows(tables: Mapping[str, pd.DataFrame], name: str) -> pd.DataFrame:
    """The rows of ``tables[name]`` whose status is "ok"; NoValidPoints when there are none."""
    if name not in tables:
        raise KeyError(f"no {name!r} table among {sorted(tables)}")
    rows = ok_rows(tables[name])
    if rows.empty:
        raise NoValidPoints(name)
    return rows


def ok_rows(table: pd.DataFrame) -> pd.DataFrame:
    """Rows whose ``status`` is ``"ok"`` (all rows if the table has no status column)."""
    if "status" not in table.columns:
        return table
    return table[table["status"].astype(str) == "ok"]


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


def sweep_axes(table: pd.DataFrame, manifest: Mapping) -> list[str]:
    """The sweep's coordinates that vary in ``table``, outermost first (the typed manifest's
    ``sweep`` maps each swept key, also the coordinate's column name, to its values)."""
    return [key for key in sweep_of(manifest) if key in table.columns and table[key].nunique(dropna=True) > 1]


def leg_length(manifest: Mapping) -> float:
    """Leg length at impact [m] of the folder's robot (the config's)."""
    return robot_of(manifest).leg_length


def sorted_valid(x: pd.Series, y: pd.Series) -> tuple[np.ndarray, np.ndarray]:
    """``(x, y)`` as float arrays sorted by x, without rows where either is NaN."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    keep = np.isfinite(x) & np.isfinite(y)
    order = np.argsort(x[keep], kind="stable")
    return x[keep][order], y[keep][order]
