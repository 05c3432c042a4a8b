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
        mfpt=(100.0, 10.0), height_std=0.002, runs=5, max_steps=60, max_iterations=30))  # 2 mm: at 1 cm no design
    # meets N = 10 since a drop of about 1 cm lifts the new stance foot off at once (D330, D332)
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


class _Problem:
    """Stands in for GaitProblem: one scaled variable, the requirement read from the limits."""

    def __init__(self, robot, start, limits, **_):
        self.required, self.z0 = limits.mfpt, None

    def scale(self, values):
        return list(values)


def _front_with(monkeypatch, solve, required):
    """front_rows over ``required`` with ``solve`` as the solver, and the gait's checks stubbed: a
    prepared gait is its cost, the chain and Monte Carlo say it walks (rows: cost_of_transport)."""
    from types import SimpleNamespace

    from arcstudy.analysis.optimize import Limits
    from arcstudy.studies.optimize import front

    monkeypatch.setattr(front, "GaitProblem", _Problem)
    monkeypatch.setattr(front, "optimize_from", solve)
    monkeypatch.setattr(front, "prepare", lambda robot, gait, **_: SimpleNamespace(
        gait=gait, biped=None, path=None, map=SimpleNamespace(xi_c=1.0)))
    monkeypatch.setattr(front, "surrogate_mfpt", lambda *a, **k: SimpleNamespace(mfpt=1e4))
    monkeypatch.setattr(front, "monte_carlo", lambda *a, **k: {"mfpt_mc_low": 5e3, "mfpt_mc_high": 2e4})
    options = OptimizeOptions(starts=1, require=RequireOptions(mfpt=required, runs=1))
    return front.front_rows(RobotParams(), GaitParams(), {"limits": Limits(friction=0.6)}, options,
                            lambda g, xi, mu, o: {"cost_of_transport": g.gait}, lambda m, lim: [], {"radius": 0.5})


def test_backward_pass_repairs_a_point_the_solver_left_short(monkeypatch):
    """A solver that stops short at N = 10 from the unconstrained start (a dearer design) and finds
    nothing at N = 30 from it, but finds the N = 100 optimum: the backward pass solves N = 30 and
    N = 10 again from their neighbour's optimum, so the front's cost rises with N; a cost that
    still falls as N rises is the row's status, not a note."""
    from types import SimpleNamespace

    from arcstudy.studies.optimize import front

    costs = {10.0: 0.05, 30.0: None, 100.0: 0.04}  # (cost, or None: infeasible) from a cold start
    calls = []

    def solve(problem, **_):
        calls.append((problem.required, problem.z0))
        if problem.z0 is None or problem.z0[0] > 0.045 or problem.required == 100.0:
            cost = costs[problem.required]
        else:  # from a good start: that design, or a cheaper one
            cost = min(problem.z0[0], 0.035 + problem.required * 1e-5)
        feasible = cost is not None
        return SimpleNamespace(feasible=feasible, objective=cost if feasible else math.nan,
                               values={"c": cost} if feasible else {}, gait=cost, converged=feasible,
                               iterations=3, max_violation=0.0 if feasible else 1.0, active=(), seconds=0.1,
                               reason="" if feasible else "no feasible design found")

    rows = _front_with(monkeypatch, solve, (100.0, 10.0, 30.0))
    assert [r["required_mfpt"] for r in rows] == [10.0, 30.0, 100.0]
    assert [r["status"] for r in rows] == ["ok", "ok", "ok"]
    cost = [r["cost_of_transport"] for r in rows]
    assert cost == sorted(cost) and cost[-1] == 0.04
    assert cost[0] < 0.05  # the repair found a cheaper design than the point the solver stopped at
    assert all("solved again from the optimum of N" in r["reason"] for r in rows[:2])
    # N = 30 solved again from N = 100's design, then N = 10 from N = 30's
    assert calls[3:] == [(30.0, [0.04]), (10.0, [min(0.04, 0.035 + 30e-5)])]

    # a front that the solver cannot repair is named in the status
    monkeypatch.setattr(front, "FRONT_TOL", -1.0)  # every later point counts as cheaper
    rows = _front_with(monkeypatch, solve, (100.0, 10.0, 30.0))
    assert [r["status"] for r in rows][1:] == ["not_monotone", "not_monotone"]


def test_a_point_left_short_at_the_iteration_cap_is_not_converged_not_infeasible(monkeypatch):
    """A solver that ends infeasible at its iteration cap has not shown that no design meets N: the
    row says not_converged (a failure the report lists); one that ends infeasible before its cap
    keeps infeasible, the front's answer (D471)."""
    from types import SimpleNamespace

    from arcstudy.analysis.optimize import Limits
    from arcstudy.studies.optimize import front

    options = OptimizeOptions(starts=1, require=RequireOptions(mfpt=(10.0, 100.0), runs=1, max_iterations=30))
    used = {10.0: 60, 100.0: 7}  # iterations each N's solve ends after, infeasible (its restoration: 2 x 30)

    def solve(problem, **_):
        return SimpleNamespace(feasible=False, objective=math.nan, values={}, gait=None, converged=False,
                               iterations=used[problem.required], max_violation=0.01, active=(), seconds=0.1,
                               reason="no feasible design found (largest violation 0.01)")

    monkeypatch.setattr(front, "GaitProblem", _Problem)
    monkeypatch.setattr(front, "optimize_from", solve)
    rows = front.front_rows(RobotParams(), GaitParams(), {"limits": Limits(friction=0.6)}, options,
                            lambda g, xi, mu, o: {}, lambda m, lim: [], {"radius": 0.5})
    assert [r["status"] for r in rows] == ["not_converged", "infeasible"]
    assert "60-iteration cap" in rows[0]["reason"] and "0.01" in rows[0]["reason"]


@pytest.mark.slow
def test_front_is_monotone_at_the_paper_robots_small_radius():
    """R = 0.25 m, the paper's robot at mu = 0.6: the radius where 30 SLSQP iterations left the
    N = 10 point dearer than N = 100's, and on one BLAS thread met N = 10 only (D470). With the
    restoration and the trust region (D491) both points are met, and the cost rises with N. Run on
    one BLAS thread, as a sweep runs its points (sweep.threads)."""
    from arcstudy.sweep.threads import one_blas_thread

    options = OptimizeOptions(friction=0.6, clearance=0.01, xi_c=16.27, starts=1, simulate=False,
                              require=RequireOptions(mfpt=(10.0, 100.0), height_std=0.002, runs=3, max_steps=40,
                                                     max_iterations=30))
    with one_blas_thread():
        front = study.run_point(RobotParams(radius=0.25), GaitParams(), options)["optimize_front"]
    ok = [r for r in front if r["status"] == "ok"]
    assert len(ok) == 2, [(r["status"], r["reason"]) for r in front]
    assert ok[0]["cost_of_transport"] <= ok[1]["cost_of_transport"] * (1 + FRONT_TOL)
    assert all(r["mfpt_markov"] >= r["required_mfpt"] * (1 - 1e-2) for r in ok)


def test_infeasible_front_rows_are_a_result_not_failed_points():
    """A required MFPT no gait of a radius reaches is the front's answer there: the report's
    'Failed points' leaves it out, and still names a front row that broke."""
    from types import SimpleNamespace

    from arcstudy.report.build import _failures

    front = pd.DataFrame({"point": [0, 0, 1], "radius": [0.25, 0.25, 0.5], "required_mfpt": [10.0, 1000.0, 10.0],
                          "status": ["ok", "infeasible", "ok"], "reason": ["", "no feasible design found", ""]})
    spec = SimpleNamespace(expected=None)
    assert _failures(spec, {"optimize_front": front}, {}) == ""
    front.loc[2, ["status", "reason"]] = ["not_monotone", "cheaper than the front point of a smaller N"]
    text = _failures(spec, {"optimize_front": front}, {})
    assert "not_monotone" in text and "infeasible" not in text
    # elsewhere an infeasible row is still a failure
    assert "infeasible" in _failures(spec, {"optimize": front.iloc[1:2]}, {})


def test_front_points_share_each_designs_mfpt(monkeypatch):
    """Two front points (N = 10 and N = 1000) see the same designs: each design's surrogate chain is
    solved once, and what they see differs only in the MFPT row, by the required MFPTs' ratio in
    decades; a problem with the cache gives the same evaluation as one without it."""
    import numpy as np

    from arcstudy.analysis import optimize as opt
    from arcstudy.analysis.optimize import MFPT_SCALE, GaitProblem, Limits

    calls = []
    real = opt.surrogate_mfpt

    def counted(*args, **kwargs):
        calls.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(opt, "surrogate_mfpt", counted)
    free = ("stance_extension", "swing_retraction")
    shared: dict = {}
    low, high = (GaitProblem(RobotParams(radius=0.5), GaitParams(), free, "positive_work",
                             Limits(friction=0.6, mfpt=n, height_std=0.01), mfpt_cache=shared)
                 for n in (10.0, 1000.0))
    z = np.array([0.6, 0.4])
    a, b = low.evaluate(z), high.evaluate(z)
    assert len(calls) == 2  # the start design (once for both problems) and z
    row = a.groups.index("mfpt")
    assert b.ineq[row] == pytest.approx(a.ineq[row] - 2.0 / MFPT_SCALE, abs=1e-12)
    others = np.arange(a.ineq.size) != row
    assert np.array_equal(a.ineq[others], b.ineq[others]) and np.array_equal(a.eq, b.eq)
    alone = GaitProblem(RobotParams(radius=0.5), GaitParams(), free, "positive_work",
                        Limits(friction=0.6, mfpt=1000.0, height_std=0.01)).evaluate(z)
    assert np.array_equal(alone.ineq, b.ineq) and alone.objective == b.objective
    # another roughness is another MFPT: not taken from the cache
    GaitProblem(RobotParams(radius=0.5), GaitParams(), free, "positive_work",
                Limits(friction=0.6, mfpt=10.0, height_std=0.02), mfpt_cache=shared).evaluate(z)
    assert len(calls) == 2 + 2 + 2


def test_a_point_the_restoration_misses_from_the_optimum_before_is_tried_from_earlier_ones(monkeypatch):
    """The solver finds nothing at N = 100 from N = 30's optimum, but does from N = 10's: the point is
    met, says where it was restored from, and counts the iterations of both tries (D491)."""
    from types import SimpleNamespace


    optimum = {10.0: 0.03, 30.0: 0.035, 100.0: 0.04}
    calls = []

    def solve(problem, **_):
        start = None if problem.z0 is None else problem.z0[0]
        calls.append((problem.required, start))
        feasible = not (problem.required == 100.0 and start == optimum[30.0])
        cost = optimum[problem.required]
        return SimpleNamespace(feasible=feasible, objective=cost if feasible else math.nan,
                               values={"c": cost} if feasible else {}, gait=cost, converged=feasible,
                               iterations=5, max_violation=0.0 if feasible else 0.01, active=(), seconds=0.1,
                               reason="" if feasible else "no feasible design found (stalled)")

    rows = _front_with(monkeypatch, solve, (10.0, 30.0, 100.0))
    assert [r["status"] for r in rows] == ["ok", "ok", "ok"]
    assert calls[2:4] == [(100.0, optimum[30.0]), (100.0, optimum[10.0])]
    assert "restored from the optimum of N = 10" in rows[2]["reason"] and rows[2]["iterations"] == 10
