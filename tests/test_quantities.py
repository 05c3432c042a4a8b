"""A name means one quantity in every table: one unit, one dtype, declared once (issue 18).

The quantities several tables hold are declared in ``studies.quantities``; a table may reword a
quantity's description for itself, never its unit or dtype, and a name that two tables hold must
be a declared quantity (so that its meaning is written down once; ``torque_knee1`` was a sampled
force in one table and a max |force| in another, ``steps`` map iterations and steps completed).
"""

from __future__ import annotations

from collections import defaultdict

import pytest

from arcstudy.declare import Column
from arcstudy.model.params import GAIT, ROBOT
from arcstudy.studies import tables
from arcstudy.studies.quantities import QUANTITIES, as_declared, quantity
from arcstudy.sweep.registry import STUDIES


def _declared_tables():
    return {name: spec.declaration(name) for spec in STUDIES.values() for name in spec.table_names()}


def test_every_column_named_like_a_quantity_has_its_unit_and_dtype():
    wrong = [(table.name, c.name, c.dtype, c.unit) for table in _declared_tables().values() for c in table.columns
             if c.name in QUANTITIES and (c.dtype, c.unit) != (QUANTITIES[c.name].dtype, QUANTITIES[c.name].unit)]
    assert wrong == []


def test_a_name_two_tables_hold_is_a_declared_quantity():
    holders = defaultdict(set)
    for table in _declared_tables().values():
        for column in table.columns:
            holders[column.name].add(table.name)
    undeclared = {name: sorted(held) for name, held in holders.items() if len(held) > 1 and name not in QUANTITIES}
    assert undeclared == {}


def test_a_table_may_reword_a_quantity_but_not_redefine_it():
    reworded = tables.columns("xi_c | float64 | XI | optimum: pre-impact xi of the cycle")[0]
    assert reworded.description == "optimum: pre-impact xi of the cycle"
    assert (reworded.unit, reworded.dtype, reworded.symbol) == (QUANTITIES["xi_c"].unit, "float64",
                                                                QUANTITIES["xi_c"].symbol)
    with pytest.raises(ValueError, match="not the declared quantity"):
        tables.columns("speed | float64 | km h^-1 | a speed in other units")
    with pytest.raises(ValueError, match="rename the column"):
        as_declared(Column("steps", "float64", "-", "a fraction of steps"))
    assert quantity("speed", "mean forward speed").unit == QUANTITIES["speed"].unit


@pytest.mark.parametrize("name", ["radius", "step_angle", "torso_angle", "leg_length"])
def test_point_columns_are_their_parameters_columns(name):
    param = next(p for p in (*ROBOT, *GAIT) if p.key == name)
    column = QUANTITIES[name]
    assert (column.name, column.dtype, column.unit, column.symbol) == (param.key, "float64", param.unit, param.symbol)
    for table in _declared_tables().values():
        if name in table.names():
            assert table.column(name).unit == param.unit, table.name


def test_the_two_meanings_have_two_names():
    declared = _declared_tables()
    assert "max_torque_knee1" in declared["stability"].names() and "torque_knee1" not in declared["stability"].names()
    assert "max_torque_knee1" in declared["optimize"].names() and "torque_knee1" in declared["trajectory"].names()
    assert "map_iterations" in declared["basin_grid"].names() and "steps" not in declared["basin_grid"].names()
    assert "steps" in declared["terrain_runs"].names()
