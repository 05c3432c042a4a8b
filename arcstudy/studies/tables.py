"""What the studies' table declarations share: the text-table helpers, the point's columns, the
reason, the stability limits' columns. Each study's tables are its package's ``tables.py``
(``studies/<kind>/tables.py``), composed from these and the declared quantities.

Physics-free on purpose (it imports only ``arcstudy.declare``): the sweep layer reads the
declarations to write each table with an explicit pyarrow schema (units in the field metadata) and
to refuse a row that breaks it, ``arcstudy schema`` documents them, and the report takes its axis
labels from them, all without importing the physics.

Every table also gets ``point`` and the sweep coordinates first and ``status``, ``error`` last
(``arcstudy.declare.Table.full_columns``). A column that several tables hold is a declared quantity
(``studies.quantities``): a spec here may reword its description, never its unit or dtype.
"""

from __future__ import annotations

from ..declare import Column, Table
from .quantities import QUANTITIES, XI, as_declared, quantity


def columns(spec: str, symbols: dict[str, str] | None = None) -> tuple[Column, ...]:
    """Columns from a text table, one per line: ``name | dtype | unit | description``.

    The description is the rest of the line (it may hold ``|``); ``symbols`` gives axis-label names
    (matplotlib mathtext) by column name.
    """
    symbols = symbols or {}
    out = []
    for line in filter(None, (line.strip() for line in spec.splitlines())):
        name, dtype, unit, description = (part.strip() for part in line.split("|", 3))
        out.append(as_declared(Column(name, dtype, XI if unit == "XI" else unit, description, symbols.get(name, ""))))
    return tuple(out)


def table(name: str, description: str, *parts: Column | tuple[Column, ...] | str,
           symbols: dict[str, str] | None = None) -> Table:
    """A table from shared columns and text-table specs (``columns``), in order."""
    cols: list[Column] = []
    for part in parts:
        cols.extend(columns(part, symbols) if isinstance(part, str) else (part,) if isinstance(part, Column) else part)
    return Table(name, description, tuple(cols))


#: Columns every study's rows start with: the point's robot and gait as the physics saw them
#: (their parameters' ``Param.column()``).
BASE = tuple(quantity(name) for name in ("radius", "step_angle", "torso_angle", "leg_length"))

#: Columns several tables share, by name: the declared quantities.
SHARED = QUANTITIES
#: Why a row's status is not "ok" (a physical outcome), or "" when it is.
REASON = SHARED["reason"]

#: The columns issue 11 adds to the stability table (friction at impact, limits along the cycle).
STABILITY_LIMIT_COLUMNS = (
    quantity("impact_modes"),
    Column("impact_solutions", "int64", "-", "number of consistent mode pairs (1 = unique; 0 = none)"),
    quantity("friction_landing"), quantity("friction_trailing"), quantity("stance_friction"),
    quantity("stance_normal_force"), quantity("clearance"),
    *(quantity(f"max_torque_{joint}") for joint in ("knee1", "knee2", "hip1", "hip2")),
    quantity("speed", "average walking speed of the cyclic step"),
)
