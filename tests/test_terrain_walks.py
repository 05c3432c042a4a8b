"""The Monte Carlo's walks (``Simulator.walks``: no step records, no statistics but the
clearance) and the Monte Carlo tolerance (``terrain.mc_rtol``).

Two routes through the same walks: each walk by ``Simulator.run`` (the compiled step loop with
every statistic, and the Python step loop over the same kernels) against ``walks``; then the MFPT
at the Monte Carlo tolerance against the MFPT at rtol 1e-10 on the same streams.
"""

from __future__ import annotations

import numpy as np
import pytest

from arcstudy.analysis.first_passage import geometric_mfpt
from arcstudy.bench_scale import MC_RTOL
from arcstudy.declare import as_rows
from arcstudy.model.params import GaitParams, RobotParams
from arcstudy.sim.hybrid import Simulator, cycle_start_state
from arcstudy.studies.terrain import point as terrain
from arcstudy.studies.simulation.point import gains_from
from arcstudy.studies.step_height.point import make_simulator, prepare_cycle
from arcstudy.studies.terrain.options import TerrainOptions


@pytest.fixture(scope="module")
def cycle():
    options = TerrainOptions(markov=False)
    g, _ = prepare_cycle(RobotParams(radius=0.5), GaitParams(), options)
    return g, options, cycle_start_state(g.biped, g.path, g.map.xi_c)


def _heights(g, std, walks, steps, seed=11):
    key = terrain.point_key(g.robot, g.gait)
    return np.array([terrain.draw_heights(terrain.run_stream(seed, key, 0, r), std, "normal", steps)
                     for r in range(walks)])


@pytest.mark.slow
def test_walks_end_as_each_walk_run_with_its_records(cycle):
    """Steps completed and the fall, walk by walk, equal to ``run`` of each walk, on ground rough
    enough for several kinds of fall, and a level walk that does not fall."""
    g, options, (q0, dq0) = cycle
    heights = np.vstack([_heights(g, 0.02, 10, 40), np.zeros((1, 40))])
    sim = make_simulator(g, options)
    completed, status = sim.walks(q0, dq0, heights)
    alone = [terrain.walk(sim, q0, dq0, list(h)) for h in heights]
    assert list(zip(completed.tolist(), status)) == alone
    assert len({s for s in status if s != "ok"}) >= 2 and status[-1] == "ok" and completed[-1] == 40
    # the reference step loop over the same kernels (no compiled loop): the same walks
    python = Simulator(g.biped, g.path, engine="reference", gains=gains_from(options), friction=g.gait.friction, rtol=options.rtol,
                       atol=options.atol, sample_rate=0.0, max_step_time=options.max_step_time)
    for h, walk in zip(heights[:4], alone[:4]):
        result = python.reference_run(q0, dq0, len(h), record=False, ground=list(h))
        ok = sum(1 for rec in result.steps if rec.status == "ok")
        assert (len(h) if result.status == "ok" else ok, result.status) == walk


def test_monte_carlo_does_not_depend_on_how_walks_are_grouped(monkeypatch):
    """The run rows are the same with the heights drawn 3 walks at a time as with the default, and
    as with ``record: true`` (one ``run`` per walk, every step kept)."""
    options = TerrainOptions(height_std=0.012, runs=8, max_steps=30, markov=False, seed=5)
    point = (RobotParams(radius=0.5), GaitParams())
    default = as_rows(terrain.run_point(*point, options)["terrain_runs"])
    monkeypatch.setattr(terrain, "WALK_CHUNK", 3)
    grouped = as_rows(terrain.run_point(*point, options)["terrain_runs"])
    recorded = as_rows(terrain.run_point(*point, options.model_copy(update={"record": True}))["terrain_runs"])
    assert grouped == default == recorded
    assert any(not r["censored"] for r in default)


@pytest.mark.slow
def test_mfpt_at_the_monte_carlo_tolerance_lies_in_the_interval_at_rtol_1e10(cycle):
    """D231's tolerance (the bench's and the large configs'): on the same 120 walks (R = 0.5,
    height_std 12 mm, up to 60 steps), the MFPT at mc_rtol = 1e-4 lies inside the 95 % interval of
    the MFPT at rtol = atol = 1e-10, and nearly every walk ends the same (the tolerance moves a
    fall only where a walk grazes a limit)."""
    g, options, (q0, dq0) = cycle
    heights = _heights(g, 0.012, 120, 60, seed=2)
    precise = make_simulator(g, options.model_copy(update={"rtol": 1e-10, "atol": 1e-10}))
    loose = terrain.walk_simulator(g, options.model_copy(update={"mc_rtol": MC_RTOL}))
    assert loose.rtol == loose.atol == MC_RTOL == 1e-4
    estimates, ends = [], []
    for sim in (precise, loose):
        completed, status = sim.walks(q0, dq0, heights)
        fell = np.array([s != "ok" for s in status])
        estimates.append(geometric_mfpt(int(fell.sum()), int(completed.sum())))
        ends.append(list(zip(completed.tolist(), status)))
    reference, monte_carlo = estimates
    assert reference.falls >= 30  # enough falls for the interval to mean something
    assert reference.low <= monte_carlo.mfpt <= reference.high, (reference, monte_carlo)
    assert sum(a != b for a, b in zip(*ends)) <= 3
