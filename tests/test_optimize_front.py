"""Robustness as a requirement (issue 20): the front of cost against required MFPT at one radius,
its checks, and the decision and weighted-score tables made from the written tables."""

import math

import pandas as pd
import pytest

from arcstudy.model.params import GaitParams, RobotParams
from arcstudy.studies.optimize import point as study
from arcstudy.studies.optimize.front import FRONT_TOL, MC_WIDEN, summarize
from arcstudy.studies.optimize.tables import DECISION, OPTIMIZE_FRONT, RADIUS_SCORES
from arcstudy.studies.optimize.options import OptimizeOptions, RequireOptions


@pytest.mark.slow
def test_front_is_monotone_meets_each_requirement_and_is_checked_by_monte_carlo(tmp_path):
    options = OptimizeOptions(starts=1, steps=2, require=RequireOptions(
        mfpt=(100.0, 10.0), height_std=0.01, runs=5, max_steps=60, max_iterations=30))
    tables = study.run_point(RobotParams(radius=0.5), GaitParams(), options)
    main, front = tables["optimize"][0], tables["optimize_front"]
    assert [r["required_mfpt"] for r in front] == [10.0, 100.0]  # solved in increasing order
    for row in front:
        OPTIMIZE_FRONT.conform(row)
    ok = [r for r in front if r["status"] == "ok"]
    assert ok, [r["reason"] for r in front]
    previous = main["cost_of_transport"] * (1 - FRONT_TOL)  # the optimum without a requirement
    for row in ok:
        assert row["mfpt_markov"] >= row["required_mfpt"] * (1 - 1e-2)
        assert row["cost_of_transport"] >= previous
        assert row["cost_of_transport"] == row["cot_positive_work"]
        previous = row["cost_of_transport"] * (1 - FRONT_TOL)
        assert row["mc_steps"] > 0 and math.isfinite(row["mfpt_mc_low"])
        inside = (1 - MC_WIDEN) * row["mfpt_mc_low"] <= row["mfpt_markov"] <= (1 + MC_WIDEN) * row["mfpt_mc_high"]
        assert inside or "Monte Carlo interval" in row["reason"]
    # the tables over the sweep, from the written tables
    pd.DataFrame([{**main, "point": 0}]).to_parquet(tmp_path / "optimize.parquet")
    pd.DataFrame([{**r, "point": 0} for r in front]).to_parquet(tmp_path / "optimize_front.parquet")
    made = summarize({"optimize": tmp_path / "optimize.parquet",
                      "optimize_front": tmp_path / "optimize_front.parquet"}, options)
    decision = made["decision"]
    assert list(decision.columns) == [c.name for c in DECISION.columns]
    assert set(made["radius_scores"].columns) <= {c.name for c in RADIUS_SCORES.columns}
    met = decision[decision["radius"].notna()]
    assert (met["radius"] == 0.5).all() and len(met) >= 1
