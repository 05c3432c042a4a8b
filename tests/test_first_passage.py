"""First-passage statistics and the Markov chain, on cases whose answers are known in closed form."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.stats import norm

from arcstudy.analysis.first_passage import geometric_mfpt, survival_curve
from arcstudy.analysis.markov import StepMesh, analyse_chain, height_cdf, interpolation_weights


def test_mle_is_steps_per_fall():
    est = geometric_mfpt(falls=40, completed=3960)
    assert est.mfpt == pytest.approx(100.0)
    assert est.low < 100.0 < est.high


def test_no_fall_gives_a_lower_bound_only():
    est = geometric_mfpt(falls=0, completed=5000)
    assert math.isinf(est.mfpt) and math.isinf(est.high)
    # likelihood ratio with no fall: 5000 log(1 - p) = -1.92 -> MFPT >= 5000 / 1.92 (to 0.1 %)
    assert est.low == pytest.approx(5000 / 1.9207, rel=1e-3)


def test_interval_covers_the_truth_95_percent_of_the_time_with_censoring():
    # Geometric walks of mean 1/p cut off at 150 steps: the interval must contain 1/p in ~95 % of
    # repeated experiments (binomial standard error of the coverage over 800 trials: 0.8 %).
    rng = np.random.default_rng(12345)
    p, runs, horizon, trials = 0.01, 60, 150, 800
    hits = 0
    for _ in range(trials):
        attempts = rng.geometric(p, runs)          # steps until the fall, the falling one included
        fell = attempts <= horizon
        completed = np.where(fell, attempts - 1, horizon)
        est = geometric_mfpt(int(fell.sum()), int(completed.sum()))
        hits += est.low <= 1 / p <= est.high
    assert 0.92 <= hits / trials <= 0.98


def test_kaplan_meier_matches_the_empirical_fraction_without_censoring():
    steps = np.array([0, 2, 2, 5, 7])
    fell = np.ones(5, bool)
    s = survival_curve(steps, fell, 8)
    # P(no fall in the first k steps) = share of runs that completed at least k steps
    assert s == pytest.approx([np.mean(steps >= k) for k in range(9)])


def _one_state_mesh(boundary: float, n_h: int = 3) -> StepMesh:
    """Every step returns to the same xi; a fall iff |h| > boundary."""
    heights = np.linspace(-0.5 * boundary, 0.5 * boundary, n_h)
    xi = np.full((1, n_h), 10.0)
    next_xi = np.full((1, n_h, n_h), 10.0)
    edges = np.empty((1, n_h, n_h + 1))
    edges[..., 1:-1] = 0.5 * (heights[1:] + heights[:-1])
    edges[..., 0], edges[..., -1] = -boundary, boundary
    return StepMesh(xi, heights, next_xi, edges, np.full((1, n_h, n_h), "ok"))


@pytest.mark.parametrize("distribution, boundary", [("normal", 0.009), ("uniform", 0.0068)])
def test_chain_of_a_memoryless_walker_is_geometric(distribution, boundary):
    std = 0.004
    fall = 1.0 - (height_cdf(boundary, std, distribution) - height_cdf(-boundary, std, distribution))
    assert 0.0 < fall < 0.1
    result = analyse_chain(_one_state_mesh(boundary), std, distribution, 10.0, horizon=50)
    assert result.mfpt == pytest.approx(1.0 / fall, rel=1e-12)
    assert result.lambda2 == pytest.approx(1.0 - fall, rel=1e-12)
    assert result.survival[50] == pytest.approx((1.0 - fall) ** 50, rel=1e-10)
    if distribution == "normal":
        assert fall == pytest.approx(2 * norm.sf(boundary / std))


def test_chain_with_two_speeds_solves_the_absorption_equations():
    # Two xi nodes; from the slow one a step falls with probability a, from the fast one b; every
    # surviving step swaps them. Expected steps from slow: m_s = 1 + (1 - a) m_f, m_f = 1 + (1 - b) m_s.
    std = 0.003
    a_edge, b_edge = 0.004, 0.008
    heights = np.array([0.0])
    xi = np.array([[5.0], [7.0]])
    next_xi = np.array([[[7.0]], [[5.0]]])
    edges = np.array([[[-a_edge, a_edge]], [[-b_edge, b_edge]]])
    mesh = StepMesh(xi, heights, next_xi, edges, np.full((2, 1, 1), "ok"))
    a = 2 * norm.sf(a_edge / std)
    b = 2 * norm.sf(b_edge / std)
    m_slow = (1 + (1 - a)) / (1 - (1 - a) * (1 - b))
    result = analyse_chain(mesh, std, "normal", 5.0, horizon=5)
    assert result.mfpt == pytest.approx(m_slow, rel=1e-12)
    assert result.lambda2 == pytest.approx(math.sqrt((1 - a) * (1 - b)), rel=1e-12)


def test_interpolation_weights_are_linear_and_clamped():
    grid = np.array([1.0, 2.0, 4.0])
    assert interpolation_weights(grid, 3.0) == [(1, 0.5), (2, 0.5)]
    assert interpolation_weights(grid, 0.0) == [(0, 1.0)]
    assert interpolation_weights(grid, 9.0) == [(2, 1.0)]


def test_a_doomed_landing_falls_one_step_later():
    """One state; next heights below -c are survived but doom the step after (a ``*_next`` node:
    it lifts off wherever it lands), those above +c fall in the step itself (a trip). Per step:
    survive s, fall now f, doomed d. The doomed walk takes one more step, the falling one (as the
    Monte Carlo counts it), so m = 1 + s m + d: m = (1 + d) / (f + d); P(no fall in 1 step) = 1 - f,
    in 2 steps s (1 - f); the quasi-stationary survival per step is s."""
    std, c = 0.004, 0.005
    heights = np.array([-0.008, -0.004, 0.0, 0.004, 0.008])
    n = len(heights)
    xi = np.full((1, n), 10.0)
    next_xi = np.full((1, n, n), 10.0)
    next_xi[:, :, 0] = next_xi[:, :, -1] = np.nan
    edges = np.empty((1, n, n + 1))
    edges[..., 1:-1] = 0.5 * (heights[1:] + heights[:-1])
    edges[..., 1], edges[..., -2] = -c, c  # the bisected fall boundaries beside the end nodes
    edges[..., 0], edges[..., -1] = -np.inf, np.inf
    failure = np.full((1, n, n), "ok", dtype=object)
    failure[:, :, 0], failure[:, :, -1] = "lift_off_next", "trip"
    mesh = StepMesh(xi, heights, next_xi, edges, failure.astype(str))
    d, f = norm.cdf(-c / std), norm.sf(c / std)
    s = 1.0 - d - f
    result = analyse_chain(mesh, std, "normal", 10.0, horizon=2)
    assert result.mfpt == pytest.approx((1.0 + d) / (f + d), rel=1e-12)
    assert result.survival[1] == pytest.approx(1.0 - f, rel=1e-12)
    assert result.survival[2] == pytest.approx(s * (1.0 - f), rel=1e-12)
    assert result.lambda2 == pytest.approx(s, rel=1e-12)
    assert result.fall_per_step == pytest.approx(f + d, rel=1e-12)
    # named as a fall of the step itself, the same heights give the chain before D440: m = 1 / (f + d)
    failure[:, :, 0] = "lift_off"
    direct = analyse_chain(StepMesh(xi, heights, next_xi, edges, failure.astype(str)), std, "normal", 10.0, horizon=2)
    assert direct.mfpt == pytest.approx(1.0 / (f + d), rel=1e-12)
