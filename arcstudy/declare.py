"""One declaration of every parameter and every table column; the other views are derived from it.

This module sits below every layer (it imports nothing of arcstudy, and pyarrow only when a schema
is asked for), so the model can declare its parameters here and the studies their tables, while the
sweep layer derives the pydantic config sections, the sweepable keys and ``docs/config.md``, the
store derives the explicit pyarrow schema of each table (units in the field metadata), and the
report derives its axis labels and column descriptions.

Example
-------
>>> STABILITY = Table("stability", "Analytic Poincaré map per point", (
...     Column("delta2", "float64", "-", "slope of the Poincaré map, delta_ss^2 delta_sigma^2"),
...     Column("case", "string", "-", "stable | neutral | unstable | no_cycle"),
... ))
>>> STABILITY.column("delta2").label
'delta2 [-]'
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

#: The dtypes a column may have, as pyarrow / pandas name them.
DTYPES = ("float64", "int64", "bool", "string")


class RowSchemaError(ValueError):
    """A study row that breaks its table's declaration (unknown column, wrong type, no status)."""


@dataclass(frozen=True)
class Param:
    """One physical or design parameter: its config key, attribute, unit, bounds and default.

    Parameters
    ----------
    key : str
        Dotted key inside its config section (``"torso.mass"``, ``"step_angle"``).
    attr : str
        Attribute of the parameter object the physics reads (``RobotParams.torso_mass``).
    unit : str
        SI unit, as shown in brackets (``"kg m^2"``, ``"rad"``, ``"-"``).
    default : float or tuple or None
        Default value.
    description : str
        One line, without the unit.
    gt, ge, lt, le : float, optional
        Bounds (exclusive, inclusive).
    sweepable : bool
        Whether a sweep may name it (scalars only).
    nullable : bool
        Whether ``null`` is a valid value (for example ``friction: null`` = no limit); in a config,
        ``null`` then stands for ``default``.
    symbol : str
        Name for axis labels (matplotlib mathtext allowed, ``r"foot radius $R$"``); default: the key.
    """

    key: str
    attr: str
    unit: str
    default: Any
    description: str
    gt: float | None = None
    ge: float | None = None
    lt: float | None = None
    le: float | None = None
    sweepable: bool = True
    nullable: bool = False
    symbol: str = ""

    @property
    def label(self) -> str:
        """Axis label with its unit: ``"foot radius $R$ [m]"``, or ``"torso.mass [kg]"`` without a symbol."""
        return f"{self.symbol or self.key} [{pretty_unit(self.unit)}]"

    def column(self) -> "Column":
        """The table column of this parameter as a sweep coordinate (named by its key)."""
        return Column(self.key, "float64", self.unit, self.description, self.symbol)

    def bounds(self) -> dict[str, float]:
        """The bounds that are set, as pydantic ``Field`` keyword arguments."""
        return {name: value for name in ("gt", "ge", "lt", "le")
                if (value := getattr(self, name)) is not None}

    def check(self, value: float) -> str | None:
        """Why ``value`` is out of bounds, or None."""
        for name, ok, symbol in (("gt", value.__gt__, ">"), ("ge", value.__ge__, ">="),
                                 ("lt", value.__lt__, "<"), ("le", value.__le__, "<=")):
            bound = getattr(self, name)
            if bound is not None and not ok(bound):
                return f"{self.key} must be {symbol} {bound:g} [{self.unit}], got {value!r}"
        return None


@dataclass(frozen=True)
class Column:
    """One column of a table: name, dtype, unit and what it holds.

    Parameters
    ----------
    name : str
        Column name in the parquet file.
    dtype : {"float64", "int64", "bool", "string"}
    unit : str
        SI unit (``"-"`` for dimensionless or categorical).
    description : str
        One line, without the unit.
    symbol : str
        Name for axis labels (matplotlib mathtext allowed, ``r"$\\delta_{ss}$"``); default: the name.
    """

    name: str
    dtype: str
    unit: str = "-"
    description: str = ""
    symbol: str = ""

    def __post_init__(self):
        if self.dtype not in DTYPES:
            raise ValueError(f"column {self.name!r}: dtype {self.dtype!r} is not one of {DTYPES}")

    @property
    def label(self) -> str:
        """Axis label: ``"xi_c [(kg m²/s)²]"`` (the symbol, when declared, instead of the name)."""
        return f"{self.symbol or self.name} [{pretty_unit(self.unit)}]"

    def arrow_field(self):
        """The pyarrow field, with ``unit`` and ``description`` in its metadata."""
        import pyarrow as pa

        types = {"float64": pa.float64(), "int64": pa.int64(), "bool": pa.bool_(), "string": pa.string()}
        return pa.field(self.name, types[self.dtype], nullable=True,
                        metadata={b"unit": self.unit.encode(), b"description": self.description.encode()})

    def coerce(self, value: Any) -> Any:
        """``value`` as this column's Python type; RowSchemaError when it is not one."""
        if value is None:
            return None
        item = getattr(value, "item", None)
        if item is not None and getattr(value, "ndim", 1) == 0:
            value = item()
        if self.dtype == "float64" and isinstance(value, (int, float)) and not isinstance(value, bool):
            return float(value)
        if self.dtype == "int64" and isinstance(value, int) and not isinstance(value, bool):
            return int(value)
        if self.dtype == "int64" and isinstance(value, float) and value.is_integer():
            return int(value)
        if self.dtype == "bool" and isinstance(value, bool):
            return value
        if self.dtype == "string" and isinstance(value, str):
            return value
        raise RowSchemaError(f"column {self.name!r} is {self.dtype}, got {type(value).__name__} {value!r}")

    def coerce_array(self, values: Any, n: int) -> Any:
        """``values`` (an array of ``n``, or one value for every row) as this column's type, the
        rule of ``coerce`` applied to a whole column: a numpy array of float64, int64, bool or object
        (str), or a pyarrow array of the declared type; None for a column that is all null.
        RowSchemaError when it does not fit."""
        import numpy as np

        if values is None:
            return None
        if _is_arrow(values):
            return self._coerce_arrow(values)
        if np.ndim(values) == 0:  # one value for every row (a base column, the status)
            value = self.coerce(values)
            if value is None:
                return None
            kind = {"float64": np.float64, "int64": np.int64, "bool": np.bool_, "string": object}[self.dtype]
            return np.full(n, value, dtype=kind)
        array = np.asarray(values)
        if array.ndim != 1:
            raise RowSchemaError(f"column {self.name!r}: expected a 1-d array, got shape {array.shape}")
        kind = array.dtype.kind
        if self.dtype == "float64" and kind in "fiu":
            return array.astype(np.float64, copy=False)
        if self.dtype == "int64" and kind in "iu":
            return array.astype(np.int64, copy=False)
        if self.dtype == "int64" and kind == "f" and bool(np.all(np.isfinite(array) & (array == np.round(array)))):
            return array.astype(np.int64)
        if self.dtype == "bool" and kind == "b":
            return array
        if self.dtype == "string" and kind == "U":
            return array.astype(object)
        if kind == "O":  # mixed Python objects (None among numbers, str): value by value
            return np.array([self.coerce(value) for value in array], dtype=object)
        raise RowSchemaError(f"column {self.name!r} is {self.dtype}, got an array of {array.dtype}")

    def _coerce_arrow(self, values: Any) -> Any:
        import pyarrow as pa

        checks = {"float64": lambda t: pa.types.is_floating(t) or pa.types.is_integer(t),
                  "int64": pa.types.is_integer, "bool": pa.types.is_boolean,
                  "string": lambda t: pa.types.is_string(t) or pa.types.is_large_string(t)}
        if not (checks[self.dtype](values.type) or pa.types.is_null(values.type)):
            raise RowSchemaError(f"column {self.name!r} is {self.dtype}, got an Arrow array of {values.type}")
        return values.cast(self.arrow_field().type)


#: Every table ends with these two: ``status`` is "ok" or the named outcome, ``error`` the
#: traceback's last line when ``status`` is "error".
STATUS = Column("status", "string", "-", "ok, a named physical outcome (rocked_back, lift_off, ...), or error")
ERROR = Column("error", "string", "-", "for status 'error': the exception, Type: message")
POINT = Column("point", "int64", "-", "index of the sweep point (the Cartesian product, last key fastest)")


@dataclass(frozen=True)
class Table:
    """One table a study writes: its name and its columns (``point``, the sweep coordinates, then
    these, then ``status`` and ``error``).

    Parameters
    ----------
    name : str
        Stem of the parquet file (``OUT/<sweep>/<name>.parquet``).
    description : str
        What one row is.
    columns : tuple of Column
        The study's columns, in order (without point, coordinates, status, error).
    """

    name: str
    description: str
    columns: tuple[Column, ...] = field(default_factory=tuple)

    def __post_init__(self):
        names = [c.name for c in self.columns]
        duplicated = {n for n in names if names.count(n) > 1}
        if duplicated:
            raise ValueError(f"table {self.name!r} declares {sorted(duplicated)} twice")

    def column(self, name: str) -> Column:
        for column in (*self.columns, STATUS, ERROR, POINT):
            if column.name == name:
                return column
        raise KeyError(f"table {self.name!r} has no column {name!r}")

    def names(self) -> list[str]:
        return [c.name for c in self.columns]

    def full_columns(self, coords: Iterable[Column] = ()) -> list[Column]:
        """``point``, the sweep coordinates, the study's other columns, ``status``, ``error``.

        A coordinate the study also declares (``radius``) comes first, as a coordinate, with the
        study's declaration of it.
        """
        coords = [self.column(c.name) if c.name in self.names() else c for c in coords]
        swept = {c.name for c in coords}
        return [POINT, *coords, *(c for c in self.columns if c.name not in swept), STATUS, ERROR]

    def arrow_schema(self, coords: Iterable[Column] = ()):
        """Explicit pyarrow schema of the table, with units and descriptions in the field metadata."""
        import pyarrow as pa

        return pa.schema([c.arrow_field() for c in self.full_columns(coords)])

    def conform(self, row: Mapping[str, Any]) -> dict[str, Any]:
        """A row checked against the declaration: every key declared, every value of its dtype,
        ``status`` present; missing columns become None (null). RowSchemaError otherwise."""
        known = self._known(row, "a row has")
        return {name: column.coerce(row.get(name)) for name, column in known.items()}

    def _known(self, keys: Mapping[str, Any], what: str) -> dict[str, Column]:
        """The declared columns (status and error included), after checking that ``keys`` has a
        ``status`` and nothing undeclared."""
        if "status" not in keys:
            raise RowSchemaError(f"table {self.name!r}: {what} no 'status'")
        known = {c.name: c for c in (*self.columns, STATUS, ERROR)}
        unknown = [key for key in keys if key not in known]
        if unknown:
            raise RowSchemaError(f"table {self.name!r}: undeclared columns {unknown}")
        return known

    def conform_columns(self, columns: Any) -> tuple[int, dict[str, Any]]:
        """Columns checked against the declaration column-wise, as ``conform`` checks a row.

        Parameters
        ----------
        columns : mapping of str to array, or a pyarrow Table / RecordBatch
            Equal-length arrays (numpy, lists, Arrow), one per column; a single value (not an
            array) stands for the same value in every row. ``status`` is required.

        Returns
        -------
        (int, dict)
            The number of rows, and every declared column (status and error included) as
            ``Column.coerce_array`` gives it (None: all null).

        Raises
        ------
        RowSchemaError
            No ``status``, an undeclared column, arrays of unequal lengths, no array at all (then
            the number of rows is unknown), or a column whose values do not fit its dtype.
        """
        if _is_arrow_table(columns):
            columns = {name: columns.column(name) for name in columns.column_names}
        if not isinstance(columns, Mapping):
            raise RowSchemaError(f"table {self.name!r}: columns must be a mapping of arrays or an Arrow "
                                 f"table, got {type(columns).__name__}")
        known = self._known(columns, "the columns have")
        lengths = {key: len(value) for key, value in columns.items() if _sized(value)}
        if not lengths:
            raise RowSchemaError(f"table {self.name!r}: no column is an array, so the number of rows is unknown")
        if len(set(lengths.values())) > 1:
            raise RowSchemaError(f"table {self.name!r}: columns of unequal lengths {lengths}")
        n = next(iter(lengths.values()))
        try:
            return n, {name: column.coerce_array(columns.get(name), n) for name, column in known.items()}
        except RowSchemaError as exc:
            raise RowSchemaError(f"table {self.name!r}: {exc}") from None


def _sized(value: Any) -> bool:
    return value is not None and not isinstance(value, (str, bytes)) and hasattr(value, "__len__")


def as_rows(table: Any) -> list[dict[str, Any]]:
    """A study's table as a list of row dicts, whether it came as rows or as columns (a mapping of
    arrays with single values for every row, or an Arrow table): for notebooks and tests."""
    if isinstance(table, list):
        return table
    if _is_arrow_table(table):
        return table.to_pylist()
    lengths = [len(value) for value in table.values() if _sized(value)]
    n = lengths[0] if lengths else 0
    columns = {}
    for key, value in table.items():
        if not _sized(value):
            columns[key] = [value] * n
        elif _is_arrow(value):
            columns[key] = value.to_pylist()
        else:
            columns[key] = value.tolist() if hasattr(value, "tolist") else list(value)
    return [{key: column[i] for key, column in columns.items()} for i in range(n)]


def _is_arrow(values: Any) -> bool:
    """Whether ``values`` is a pyarrow Array or ChunkedArray (without importing pyarrow)."""
    return type(values).__module__.startswith("pyarrow") and hasattr(values, "cast")


def _is_arrow_table(values: Any) -> bool:
    """Whether ``values`` is a pyarrow Table or RecordBatch (without importing pyarrow)."""
    return type(values).__module__.startswith("pyarrow") and hasattr(values, "column_names")


_SUPERSCRIPTS = str.maketrans("0123456789-", "⁰¹²³⁴⁵⁶⁷⁸⁹⁻")


def pretty_unit(unit: str) -> str:
    """``"kg m^2 s^-1"`` -> ``"kg m² s⁻¹"`` (exponents as superscripts, for labels)."""
    import re

    return re.sub(r"\^(-?[0-9]+)", lambda m: m[1].translate(_SUPERSCRIPTS), unit)


def table_of(name: str, description: str, *columns: tuple) -> Table:
    """Shorthand: ``table_of("energy", "...", ("work_abs", "float64", "J", "absolute work"), ...)``."""
    return Table(name, description, tuple(Column(*spec) for spec in columns))


def merge_columns(*groups: Iterable[Column]) -> tuple[Column, ...]:
    """Concatenate column groups (shared leading columns, then a study's own)."""
    out: list[Column] = []
    for group in groups:
        out.extend(group)
    return tuple(out)

