"""The one declaration of parameters and table columns, and the views derived from it.

Each test states a consequence a user relies on: a parameter declared once is a dataclass field,
a config key with its bounds and unit, a sweep key and an axis label; a table declared once is the
parquet schema (units in the field metadata) that every row is checked against.
"""

from __future__ import annotations

import dataclasses
import math

import pyarrow.parquet as pq
import pytest
from pydantic import ValidationError

from arcstudy.declare import Column, Param, RowSchemaError, Table
from arcstudy.model.params import GAIT, ROBOT, GaitParams, RobotParams
from arcstudy.studies import tables
from arcstudy.studies.simulation.tables import TRAJECTORY
from arcstudy.studies.stability.tables import STABILITY
from arcstudy.sweep.config import SWEEP_KEYS, GaitConfig, RobotConfig, parse_config
from arcstudy.sweep.registry import STUDIES, StudySpec
from arcstudy.sweep.runner import run_sweep


def test_dataclass_fields_are_the_declared_parameters():
    assert [f.name for f in dataclasses.fields(RobotParams)] == [p.attr for p in ROBOT]
    assert [f.name for f in dataclasses.fields(GaitParams)] == [p.attr for p in GAIT]
    assert RobotParams() == RobotParams(**{p.attr: p.default for p in ROBOT})
    assert GaitParams().friction == math.inf  # the declared default; `friction: null` in a config


@pytest.mark.parametrize("param", [*ROBOT, *GAIT], ids=lambda p: p.key)
def test_each_parameter_is_a_config_key_with_its_bounds_and_unit(param: Param):
    model = RobotConfig if param in ROBOT else GaitConfig
    path = param.key.split(".")
    info = model.model_fields[path[0]]
    if len(path) == 2:
        info = info.annotation.model_fields[path[1]]
    assert info.description.endswith(f"[{param.unit}]")
    assert (param.key in SWEEP_KEYS) == param.sweepable
    for bound, value in param.bounds().items():
        # a value just across the bound is refused, naming the key
        outside = value - 1e-9 if bound in ("gt", "ge") else value + 1e-9
        if bound in ("gt", "lt"):
            outside = value
        data = {path[0]: {path[1]: outside}} if len(path) == 2 else {path[0]: outside}
        with pytest.raises(ValidationError):
            model.model_validate(data)
    given = None if param.nullable else param.default  # `friction: null` is the default, no limit
    nested = {path[0]: {path[1]: given}} if len(path) == 2 else {path[0]: given}
    params = model.model_validate(nested).to_params()
    assert getattr(params, param.attr) == param.default


def test_a_swept_coordinate_column_carries_its_unit(tmp_path):
    config = parse_config({"study": "stability", "sweep": {"torso.mass": [12.0, 18.0]}}, default_name="m")
    result = run_sweep(config, tmp_path, progress=False)
    schema = pq.read_schema(result.table_path)
    assert schema.names[:2] == ["point", "torso.mass"]
    assert schema.field("torso.mass").metadata[b"unit"] == b"kg"
    assert schema.field("xi_c").metadata[b"unit"] == tables.XI.encode()
    assert schema.field("cycle_completes").type == "bool"
    assert result.read_table()["torso.mass"].tolist() == [12.0, 18.0]


def test_every_study_declares_its_tables():
    seen: dict[str, Table] = {}
    for spec in STUDIES.values():
        for name in spec.table_names():
            declared = spec.declaration(name)
            assert declared is not None and declared.name == name, (spec.name, name)
            assert seen.setdefault(name, declared) is declared, f"two declarations of table {name}"


def test_same_column_name_means_the_same_unit_in_every_table():
    units: dict[str, set[str]] = {}
    declared = {name: spec.declaration(name) for spec in STUDIES.values() for name in spec.table_names()}
    for table in declared.values():
        for column in table.columns:
            units.setdefault(column.name, set()).add(column.unit)
    assert {name: u for name, u in units.items() if len(u) > 1} == {}


def test_trajectory_declaration_matches_the_simulator_samples():
    from arcstudy.sim.hybrid import TRAJECTORY_COLUMNS

    declared = [c.name for c in TRAJECTORY.columns]
    assert declared == [c.name for c in tables.BASE] + list(TRAJECTORY_COLUMNS) + ["x_origin"]


# --------------------------------------------------------------------------------------------------
# rows that break the declaration are bugs

def _broken(robot, gait, options=None):
    return BROKEN_ROWS[robot.radius]


BROKEN_ROWS = {
    0.1: {"broken": [{"radius": 0.1, "value": 1.0, "status": "ok"}]},     # fine
    0.2: {"broken": [{"radius": 0.2, "value": 1.0}]},                      # no status
    0.3: {"broken": [{"radius": 0.3, "value": "1.0", "status": "ok"}]},   # a string in a float column
    0.4: {"broken": [{"radius": 0.4, "velue": 1.0, "status": "ok"}]},     # undeclared column
    0.5: {"radius": 0.5, "value": 1.0, "status": "ok"},                    # not {table: rows}
    0.6: {"broken": [], "other": [{"status": "ok"}]},                      # an undeclared table
}
BROKEN = StudySpec(name="broken", table="broken", run=_broken, description="test", tables=(
    Table("broken", "test", (tables.BASE[0], Column("value", "float64", "m", "a value"))),))


@pytest.fixture
def broken_study(monkeypatch):
    monkeypatch.setitem(STUDIES, "broken", BROKEN)


def test_a_row_that_breaks_its_table_is_an_error_not_a_result(tmp_path, broken_study):
    config = parse_config({"study": "broken", "sweep": {"radius": sorted(BROKEN_ROWS)}}, default_name="b")
    result = run_sweep(config, tmp_path, progress=False)
    table = result.read_table()
    assert table["status"].tolist() == ["ok"] + ["error"] * 5
    assert all(e.startswith("RowSchemaError: ") for e in table["error"][1:]), table["error"].tolist()
    assert "no 'status'" in table["error"][1] and "'value' is float64" in table["error"][2]
    assert "undeclared columns ['velue']" in table["error"][3]
    assert result.errors == 5
    errors = result.manifest["errors"]
    assert [e["point"] for e in errors] == [1, 2, 3, 4, 5]
    assert all("Traceback (most recent call last)" in e["traceback"] for e in errors)


def test_conform_refuses_what_the_declaration_does_not_allow():
    with pytest.raises(RowSchemaError):
        STABILITY.conform({"radius": 0.5})
    with pytest.raises(RowSchemaError):
        STABILITY.conform({"cycle_completes": 1.0, "status": "ok"})
    row = STABILITY.conform({"radius": 1, "status": "ok"})
    assert row["radius"] == 1.0 and isinstance(row["radius"], float) and row["xi_c"] is None
