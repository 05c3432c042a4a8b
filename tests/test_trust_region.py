"""The front's solver (D491) on a problem with a closed-form answer: the restoration is the
projection onto the feasible set, the trust region ends at the constrained optimum, and every
design it passes through is feasible."""

import math

import numpy as np
import pytest

from arcstudy.analysis import optimize as opt
from arcstudy.analysis.optimize import Evaluation


class Disk:
    """Minimise |z - target|^2 over the unit box, inside a disk of radius r about c: stands in for
    GaitProblem (evaluate, objective, derivatives, f_scale) with exact derivatives."""

    def __init__(self, target, centre=(0.0, 0.0), radius=0.8):
        self.target, self.c, self.r = np.asarray(target, float), np.asarray(centre, float), radius
        self.f_scale, self.seen = 1.0, []

    def evaluate(self, z):
        z = np.asarray(z, float)
        self.seen.append(z.copy())
        d = z - self.c
        return Evaluation(True, float(np.sum((z - self.target) ** 2)), np.zeros(0),
                          np.array([self.r ** 2 - d @ d]), ["disk"])

    def objective(self, z):
        return self.evaluate(z).objective

    def derivatives(self, z):
        z = np.asarray(z, float)
        return 2.0 * (z - self.target), np.zeros((0, z.size)), -2.0 * (z - self.c)[None, :]


def test_restoration_is_the_projection_onto_the_feasible_set():
    problem = Disk(target=(0.0, 0.0))
    start = np.array([0.9, 0.6])  # outside the disk of radius 0.8 about 0
    found, iterations, _ = opt.restore(problem, start, 30)
    assert found is not None and opt.feasible(problem, found)
    nearest = 0.8 * start / np.linalg.norm(start)  # the projection, in closed form
    assert np.linalg.norm(found - nearest) < 1e-3 and iterations <= 30


@pytest.mark.parametrize("target", [(1.0, 0.5), (0.2, 0.3)])
def test_descent_reaches_the_constrained_optimum_through_feasible_designs(target):
    problem = Disk(target=target)
    start = np.array([0.05, 0.05])  # feasible, far from the answer
    z, used, converged = opt.descend(problem, start, 200)
    target = np.asarray(target)
    answer = target if np.linalg.norm(target) <= 0.8 else 0.8 * target / np.linalg.norm(target)
    assert converged and used <= 200
    assert np.linalg.norm(z - answer) < 1e-3
    # the cost never rose along the accepted designs: the answer is no dearer than the start
    assert problem.objective(z) <= problem.objective(start)
    assert opt.feasible(problem, z)


def test_the_answer_meets_the_constraints_even_when_the_budget_runs_out():
    """Two iterations cannot reach the optimum: the design returned is still feasible, cheaper
    than the start, and the descent says it did not converge."""
    problem = Disk(target=(1.0, 0.5))
    start = np.array([0.05, 0.05])
    z, used, converged = opt.descend(problem, start, 2)
    assert not converged and used == 2
    assert opt.feasible(problem, z) and problem.objective(z) < problem.objective(start)


def test_optimize_from_an_infeasible_start_restores_then_descends():
    """optimize_from on a real GaitProblem whose start misses its MFPT requirement: the answer
    meets every constraint (its own evaluation, then the surrogate MFPT recomputed at the answer's
    gait apart from the problem), within the iteration budget."""
    from arcstudy.analysis.mfpt_surrogate import surrogate_mfpt
    from arcstudy.control.reference import design_reference
    from arcstudy.model.biped import Biped
    from arcstudy.model.params import GaitParams, RobotParams

    robot = RobotParams(radius=0.5)
    limits = opt.Limits(friction=math.inf, delta2_max=0.999, clearance=0.002, mfpt=10.0, height_std=0.01)
    problem = opt.GaitProblem(robot, GaitParams(), ("stance_extension", "swing_retraction", "torso_angle"),
                              "positive_work", limits)
    start_mfpt = problem.evaluate(problem.z0).metrics["mfpt_surrogate"]
    assert start_mfpt < 10.0  # the requirement is not met at the start
    res = opt.optimize_from(problem, max_iterations=30)
    assert res.feasible and res.max_violation <= opt.ACTIVE_TOL and res.iterations <= 30
    biped = Biped(robot)
    path = design_reference(biped, res.gait, landing=("stick",))
    again = surrogate_mfpt(biped, path, res.xi_pre, 0.01).mfpt
    assert again >= 10.0 * 10 ** (-opt.ACTIVE_TOL * opt.MFPT_SCALE) and math.isfinite(res.objective)


def test_a_start_that_cannot_be_evaluated_is_an_infeasible_result_not_an_error():
    """optimize_from from a design whose impact has no solution (a front point whose start is such a
    gait): an infeasible result with the evaluation's reason, not an exception."""
    from arcstudy.model.params import GaitParams, RobotParams

    problem = opt.GaitProblem(RobotParams(radius=0.5), GaitParams(), ("stance_extension", "swing_retraction"),
                              "positive_work", opt.Limits(friction=0.6, mfpt=10.0))
    problem.z0 = np.array([0.5, 0.5])
    problem._cache[problem.z0.tobytes()] = problem._invalid("impact: neither case is consistent")
    res = opt.optimize_from(problem, max_iterations=5)
    assert not res.feasible and "neither case is consistent" in res.reason and math.isnan(res.kkt_residual)
