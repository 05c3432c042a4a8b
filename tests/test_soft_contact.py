"""The soft_contact study: the paper's gait on MuJoCo's plant against the rigid simulation and the
map (delta2 from the decay of a perturbation, the cycle from an affine fit), determinism, and the
report's section drawn from its table."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from arcstudy.model.params import GaitParams, RobotParams

pytest.importorskip("mujoco", reason="mujoco is not installed (pip install 'arcstudy[mujoco]')")

from arcstudy.report.figures.soft_contact import (  # noqa: E402
    soft_contact_comparison,
    soft_contact_table,
    soft_contact_text,
)
from arcstudy.studies.soft_contact.point import _decay, _fixed_point, run_point  # noqa: E402
from arcstudy.studies.mujoco_options import MujocoOptions  # noqa: E402
from arcstudy.studies.soft_contact.options import SoftContactOptions  # noqa: E402


def test_decay_and_fixed_point_of_an_affine_map():
    a, b = 0.93, 1.2
    nominal, perturbed = [10.0], [12.0]
    for _ in range(6):
        nominal.append(a * nominal[-1] + b)
        perturbed.append(a * perturbed[-1] + b)
    assert _decay(nominal, perturbed) == pytest.approx(a, rel=1e-12)
    assert _fixed_point([nominal, perturbed]) == pytest.approx(b / (1 - a), rel=1e-10)
    assert math.isnan(_decay([1.0], [2.0]))


@pytest.fixture(scope="module")
def result():
    options = SoftContactOptions(steps=3)
    return run_point(RobotParams(radius=0.5), GaitParams(), options)


@pytest.mark.slow
def test_paper_gait_on_mujoco_matches_the_rigid_model(result):
    row = result["soft_contact"][0]
    assert row["status"] == "ok" and row["mujoco_steps"] == 3
    # the rigid simulation's decay of the perturbation is the map's slope (the map is exact)
    assert row["delta2_rigid"] == pytest.approx(row["delta2_map"], abs=1e-4)
    # MuJoCo's plant: within 1 % of the rigid model's xi and period, delta2 within 0.01 of the map's
    assert abs(row["xi_diff"]) < 0.01 and abs(row["period_diff"]) < 0.01
    assert row["delta2_mujoco"] == pytest.approx(row["delta2_map"], abs=0.01)
    assert row["double_support"] > 0 and row["penetration"] > 0
    runs = {(r["engine"], r["start"]) for r in result["soft_contact_steps"]}
    assert runs == {("rigid", "nominal"), ("rigid", "perturbed"), ("mujoco", "nominal"), ("mujoco", "perturbed")}


@pytest.mark.slow
def test_the_report_section_reads_the_table(result):
    table = pd.DataFrame(result["soft_contact"])
    text = soft_contact_text(table)
    assert "δ²" in text and "sink" in text and "ms with both feet" in text
    assert soft_contact_comparison({"soft_contact": table}, {}).axes
    shown = soft_contact_table({"soft_contact": table}, {})
    assert shown["Δξ [%]"].iloc[0] == pytest.approx(100 * table["xi_diff"].iloc[0], abs=1e-3)


@pytest.mark.slow
def test_the_same_study_twice_is_bitwise_identical():
    options = SoftContactOptions(steps=3, perturb=False,
                                 settings=(MujocoOptions(timestep=2e-4, solref=(0.004, 1.0)),))
    first = run_point(RobotParams(radius=0.25), GaitParams(), options)
    second = run_point(RobotParams(radius=0.25), GaitParams(), options)
    for table in ("soft_contact", "soft_contact_steps"):
        a, b = pd.DataFrame(first[table]), pd.DataFrame(second[table])
        assert a.equals(b)
        assert np.array_equal(a.select_dtypes("number").to_numpy(), b.select_dtypes("number").to_numpy(),
                              equal_nan=True)
