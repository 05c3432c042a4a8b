"""``study: passive``: its config section, the sweepable option fields, its rows against the declared table."""

from __future__ import annotations

import pytest

from arcstudy.studies.passive.point import run_point
from arcstudy.studies.passive.tables import PASSIVE, TABLES
from arcstudy.sweep.config import ConfigError, expand, parse_config


def test_slope_and_radius_are_sweepable():
    config = parse_config({"study": "passive", "passive": {"basin": False},
                           "sweep": {"passive.slope": [0.01, 0.002], "radius": [0.0, 0.3]}})
    points = expand(config)
    assert list(config.sweep) == ["slope", "radius"]
    assert [(p.options.slope, p.robot.radius) for p in points] == [(0.01, 0.0), (0.01, 0.3), (0.002, 0.0), (0.002, 0.3)]
    assert all(p.options.basin is False for p in points)  # the rest of the section is kept


def test_a_swept_option_out_of_bounds_names_the_axis():
    with pytest.raises(ConfigError) as error:
        parse_config({"study": "passive", "sweep": {"slope": [0.01, -0.1]}}, file="c.yaml")
    assert error.value.lines()[0].startswith("c.yaml: sweep.slope[1]: value -0.1 is invalid for passive.slope")


def test_option_fields_are_not_sweepable_for_other_studies():
    with pytest.raises(ConfigError) as error:
        parse_config({"study": "stability", "sweep": {"slope": [0.01]}})
    assert error.value.key == "sweep.slope"


def test_rows_conform_to_the_declared_table():
    assert TABLES == (PASSIVE,)
    config = parse_config({"study": "passive", "passive": {"basin": False}, "sweep": {"radius": [0.2, 1.2]}})
    rows = []
    for point in expand(config):
        rows += run_point(point.robot, point.gait, point.options or config.options)["passive"]
    ok, too_big = (PASSIVE.conform(row) for row in rows)
    assert ok["status"] == "ok" and ok["gait_found"] and ok["stable"]
    assert ok["radius_ratio"] == pytest.approx(0.2) and ok["slope"] == 0.01
    assert too_big["status"] == "radius_not_below_leg_length" and too_big["gait_found"] is False
    assert too_big["speed_mode"] is None
