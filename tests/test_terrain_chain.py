"""The terrain study's Markov chain against Monte Carlo walks of the full simulation, at a case
where every fall is one the mesh names ``*_next`` (doomed): at R = 0.5 m (paper's gains) a drop
of more than ~0.9 cm lifts the next stance foot off at that step's first instant (D330), wherever
that step would land. The walk takes that step, and the Monte Carlo counts it; before D440 the
chain counted the fall at the landing, one step early, and came out 1 step (15 %) below 1000
walks' interval at every mesh size (5.63 at 13 x 9, 5.61 at 41 x 33, against 6.61 [6.25, 7.00]).
"""

from __future__ import annotations

import numpy as np
import pytest

from arcstudy.analysis.first_passage import geometric_mfpt, survival_curve
from arcstudy.analysis.markov import analyse_chain
from arcstudy.model.params import GaitParams, RobotParams
from arcstudy.sim.hybrid import cycle_start_state
from arcstudy.studies.step_height.point import prepare_cycle
from arcstudy.studies.terrain import point as terrain
from arcstudy.studies.terrain.options import TerrainOptions


@pytest.mark.slow
def test_chain_counts_the_doomed_step_as_monte_carlo_does():
    """R = 0.5 m, sigma = 1 cm, the default 13 x 9 mesh: the chain's MFPT inside the 95 %
    interval of 1000 walks (not widened: the walks resolve 6 %, the chain's mesh error is < 0.5 %
    by its convergence to 41 x 33, D440), and its survival curve within 3 binomial standard
    errors of the walks' over the first 6 steps (the doomed walks fall at step 2 and later, not 1:
    P(no fall in 1 step) is 1.00 by both, 0.82 in 2)."""
    std = 0.010
    options = TerrainOptions(height_std=(std,), runs=1000, max_steps=200, seed=2009, cache_mesh=False)
    g, sim = prepare_cycle(RobotParams(radius=0.5), GaitParams(), options)
    q0, dq0 = cycle_start_state(g.biped, g.path, g.map.xi_c)
    _, mesh, failure = terrain.cycle_mesh(sim, g, options, q0, dq0, (std,))
    assert failure is None
    chain = analyse_chain(mesh, std, "normal", g.map.xi_c, 6)
    steps, failures, _ = terrain.monte_carlo_walks(sim, q0, dq0, options, terrain.point_key(g.robot, g.gait), 0, std)
    fell = np.array([f != "ok" for f in failures])
    assert fell.sum() > 900  # nearly every walk falls: the estimate is not the censoring's
    assert {f for f in failures if f != "ok"} <= {"lift_off", "trip"}
    mc = geometric_mfpt(int(fell.sum()), int(steps.sum()))
    assert mc.high - mc.low < 0.15 * mc.mfpt  # the interval resolves the 15 % the chain was off
    assert mc.low <= chain.mfpt <= mc.high, (chain.mfpt, mc)
    walks = np.asarray(survival_curve(steps, fell, options.max_steps), float)[:7]
    error = np.sqrt(chain.survival * (1.0 - chain.survival) / options.runs)  # binomial, at the chain's p
    assert np.all(np.abs(chain.survival - walks) <= 3.0 * error), (chain.survival, walks)
