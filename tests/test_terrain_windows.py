"""The terrain mesh's start-check windows: landing heights between two surviving mesh nodes after
which the next step starts outside its admissible set (D330), found by scanning the start margin
(the impact and the closed loop's reaction at the next step's first instant) along one integrated
step, and counted as falls by the chain.

Independent routes: the windows' edges against the full simulation's own start check (three-step
runs through the compiled step loop, its event refinement and impact, bisected), and the chain
against Monte Carlo walks of the full simulation at R = 0.2, where the mesh's nodes alone miss
the window (the chain was 2-3 times above Monte Carlo, D332).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from arcstudy.analysis.markov import StepMesh, height_moments
from arcstudy.model.params import GaitParams, RobotParams
from arcstudy.sim.hybrid import cycle_start_state
from arcstudy.studies.step_height.point import prepare_cycle
from arcstudy.studies.terrain import point as terrain
from arcstudy.studies.terrain.mesh import StepFlight, start_windows
from arcstudy.studies.terrain.options import TerrainOptions

START_FAILS = ("lift_off", "slip", "rocked_back", "no_touchdown", "fell_forward")


def test_a_window_removes_its_own_probability_from_the_landing_weights():
    """One state, three surviving nodes: without windows the weights sum to P(-inf < h < inf) = 1;
    a window (a, b) inside a cell removes P(a < h < b), and the hat functions keep the first
    moment: sum_m w_m G_m = E[h] over the surviving heights."""
    heights = np.array([-0.01, 0.0, 0.01])
    n = len(heights)
    xi = np.array([[1.0, 1.0, 1.0]])
    next_xi = np.ones((1, n, n))
    edges = np.tile(np.array([-np.inf, -0.005, 0.005, np.inf]), (1, n, 1))
    failure = np.full((1, n, n), "ok")
    plain = StepMesh(xi, heights, next_xi, edges, failure)
    window = (-0.008, -0.003)
    windows = np.full((1, n, 1, 2), np.nan)
    windows[0, 1, 0] = window
    holed = StepMesh(xi, heights, next_xi, edges, failure, windows=windows)
    std = 0.01
    w0 = plain.landing_weights(std, "normal")[0, 1]
    w1 = holed.landing_weights(std, "normal")[0, 1]
    lost, first = height_moments(*window, std, "normal")
    assert w0.sum() == pytest.approx(1.0, abs=1e-12)
    assert w0.sum() - w1.sum() == pytest.approx(lost, rel=1e-12)
    # inside a cell the hat functions reproduce h: the window's first moment is what sum w_m G_m loses
    assert float(w0 @ heights - w1 @ heights) == pytest.approx(first, rel=1e-9)
    # the other states have no window: unchanged bit for bit
    assert np.array_equal(plain.landing_weights(std, "normal")[0, 0], holed.landing_weights(std, "normal")[0, 0])


@pytest.fixture(scope="module")
def drop_window():
    """R = 0.2 (paper's gains): from the cycle's state, the step after a landing on g."""
    options = TerrainOptions(height_std=(0.008,), cache_mesh=False)
    g, sim = prepare_cycle(RobotParams(radius=0.2), GaitParams(), options)
    q0, dq0 = cycle_start_state(g.biped, g.path, g.map.xi_c)
    first = sim.run(q0, dq0, 1, record=False, ground=[0.0])
    x = np.concatenate(first.final_state)
    flight = StepFlight(sim, x, 0.0, -0.09)
    return sim, q0, dq0, flight, start_windows(flight, -0.03, 0.025, 1e-3)


def _starts_outside(sim, q0, dq0, g: float) -> bool:
    """The full simulation: after landing on g (from the cycle's state) the next step fails at its
    first instant (D330's start check in the compiled step loop)."""
    result = sim.run(q0, dq0, 3, record=False, ground=[0.0, g, 0.0])
    assert result.steps[1].status == "ok", result.steps[1]  # the landing itself survives
    return len(result.steps) > 2 and result.steps[2].duration == 0.0 and result.steps[2].status in START_FAILS


def test_the_scanned_windows_are_where_the_full_simulation_starts_outside_its_set(drop_window):
    """D332: at R = 0.2 the next stance lifts off at once after a drop of 1.5 cm, not after 1 or
    2 cm. The scan finds that window, and each of its edges is the full simulation's own (a
    bisection of three-step runs) within 0.2 mm; inside the window and 1 mm outside it the full
    simulation agrees with the scan."""
    sim, q0, dq0, flight, windows = drop_window
    assert len(windows) >= 1
    inside = [(a, b) for a, b in windows if a < -0.015 < b]
    assert inside, windows
    a, b = inside[0]
    assert -0.02 < a < -0.015 < b < -0.01
    for lo, hi in windows:
        assert _starts_outside(sim, q0, dq0, 0.5 * (lo + hi))
        for outside in (lo - 1e-3, hi + 1e-3):
            if -0.03 < outside < 0.025 and not any(u < outside < v for u, v in windows):
                assert not _starts_outside(sim, q0, dq0, outside), outside
    for edge, fails_above in ((a, True), (b, False)):
        lo, hi = edge - 1e-3, edge + 1e-3
        while hi - lo > 2e-5:
            mid = 0.5 * (lo + hi)
            if _starts_outside(sim, q0, dq0, mid) == fails_above:
                hi = mid
            else:
                lo = mid
        assert abs(0.5 * (lo + hi) - edge) < 2e-4, (edge, lo, hi)


def test_the_start_margin_is_the_reaction_just_after_the_impact(drop_window):
    """At the window's middle the margin is the normal force just after the impact, below zero:
    the closed loop's reaction at the impact's output state, recomputed here from the integrator's
    impact and closed loop (and above zero 1 cm higher, where the step is fine)."""
    sim, _, _, flight, windows = drop_window
    a, b = [(u, v) for u, v in windows if u < -0.015 < v][0]
    g = 0.5 * (a + b)
    x = flight.pre_impact(g)
    assert flight.foot(x) == pytest.approx(g, abs=1e-10)
    imp = sim.integrator.impact(x[:5], x[5:])
    assert imp.admissible
    _, _, reaction = sim.closed_loop(imp.q, imp.dq)
    assert reaction[1] < 0.0
    assert flight.start_margin(g) == pytest.approx(min(float(reaction[1]), -float(imp.dq[4]),
                                                       0.5 * math.pi - abs(float(imp.q[4]))), rel=1e-12)
    assert flight.start_margin(g + 0.01) > 0.0


def _schedule_simulator(radius: float):
    """A gait library's mesh simulator (``terrain.policy``): the state's step on the paper's path,
    the next ones on a second gait's, re-timed from each post-impact state."""
    from arcstudy.analysis.stepping import step_end
    from arcstudy.studies.terrain import policy

    options = TerrainOptions(height_std=(0.008,), cache_mesh=False)
    ga, _ = prepare_cycle(RobotParams(radius=radius), GaitParams(), options)
    gb, _ = prepare_cycle(RobotParams(radius=radius), GaitParams(swing_retraction=0.04), options)
    schedule = policy.GaitSchedule(ga.path, step_end(gb.path, gb.gait.extra_coefficients), gb.path, True)
    return ga, policy._simulator(ga, options, schedule)


@pytest.mark.parametrize("case", ["R=0.8", "R=0.5 library schedule", "R=0.8 re-timed path"])
def test_the_scan_and_the_full_simulation_agree_on_a_grid_of_landings(case):
    """After landings on h = -5, 0, +5 mm (the state) and then on g every 2.5 mm from -3 to
    +2.5 cm: the next step starts outside its set in the full simulation exactly where g lies in a
    scanned window. With a step controller that does not look ahead (a gait library's schedule),
    the step onto g and the next one are on the paths the controller gives them."""
    if case == "R=0.8":
        g, sim = prepare_cycle(RobotParams(radius=0.8), GaitParams(), TerrainOptions(height_std=(0.008,)))
    elif case == "R=0.8 re-timed path":
        from arcstudy.studies.step_height.point import make_simulator

        options = TerrainOptions(height_std=(0.008,), control={"phase": "renormalised"})
        g, _ = prepare_cycle(RobotParams(radius=0.8), GaitParams(), options)
        sim = make_simulator(g, options)
        assert sim.step_control is not None and sim.step_control.height_blind
    else:
        g, sim = _schedule_simulator(0.5)
    q0, dq0 = cycle_start_state(g.biped, g.path, g.map.xi_c)
    control, found = sim.step_control, 0
    for h in (-0.005, 0.0, 0.005):
        x = np.concatenate(sim.run(q0, dq0, 1, record=False, ground=[h]).final_state)
        next_path = None
        if control is not None:
            sim.use_path(control.after_impact(x[:5], x[5:], 0.0))

            def next_path(q, dq):
                return control.after_impact(q, dq, 0.0)
        windows = start_windows(StepFlight(sim, x, -h, -0.09, next_path), -0.03, 0.025, 1e-3)
        found += len(windows)
        for landing in np.arange(-0.03, 0.025, 0.0025):
            result = sim.run(q0, dq0, 3, record=False, ground=[h, landing, 0.0])
            if result.steps[1].status != "ok":
                continue  # the landing itself falls: the nodes' fates, not the scan's
            starts_outside = len(result.steps) > 2 and result.steps[2].duration == 0.0
            assert starts_outside == any(a < landing < b for a, b in windows), (h, landing, windows)
    if case == "R=0.8":  # D330: drops of about 0.8-2.5 cm start the next stance with R_y < 0
        assert found == 3


@pytest.mark.slow
def test_the_chain_sees_the_lift_off_window_at_the_default_mesh():
    """R = 0.2, sigma = 8 mm, the config's mesh (13 x 9 nodes): the chain against Monte Carlo of the
    full simulation, within the 95 % interval widened by 25 %. Without the windows the chain said
    35 steps against Monte Carlo's 14 (D332)."""
    options = TerrainOptions(height_std=(0.008,), runs=100, max_steps=200, seed=11, mesh_xi=13, mesh_heights=9,
                             cache_mesh=False)
    row = terrain.run_point(RobotParams(radius=0.2), GaitParams(), options)["terrain"][0]
    low = row["mfpt_mc"] - 1.25 * (row["mfpt_mc"] - row["mfpt_mc_low"])
    high = row["mfpt_mc"] + 1.25 * (row["mfpt_mc_high"] - row["mfpt_mc"])
    assert 5 < row["mfpt_mc"] < 100
    assert low <= row["mfpt_markov"] <= high, row


def test_a_start_slip_is_a_fall_of_the_landing_that_causes_it():
    """Finite friction (mu = 2, where the paper's gait at R = 0.2 still has admissible impacts):
    after a 2 cm drop the next stance foot slips at its first instant. The mesh counts that
    landing as a fall (``slip_next``, not a state that falls one step later), and the scanned window
    holds the frictionless one: R_y < 0 implies mu R_y - |R_x| < 0, so the friction cone fails
    first, on both sides."""
    from arcstudy.studies.terrain.mesh import _state_row

    options = TerrainOptions(height_std=(0.008,))
    windows = {}
    for mu in (math.inf, 2.0):
        g, sim = prepare_cycle(RobotParams(radius=0.2), GaitParams(friction=mu), options)
        q0, dq0 = cycle_start_state(g.biped, g.path, g.map.xi_c)
        x = np.concatenate(sim.run(q0, dq0, 1, record=False, ground=[0.0]).final_state)
        windows[mu] = start_windows(StepFlight(sim, x, 0.0, -0.09), -0.03, 0.025, 1e-3)
    steps = sim.run(q0, dq0, 3, record=False, ground=[0.0, -0.02, 0.0]).steps
    assert (steps[1].status, steps[2].status, steps[2].duration) == ("ok", "slip", 0.0)
    row = _state_row(sim, q0, dq0, 0.0, np.array([-0.02, 0.0, 0.01]), 5e-4, 0.08)
    assert list(row[3][:2]) == ["slip_next", "ok"]
    (a, b), = [w for w in windows[math.inf] if w[0] < -0.015 < w[1]]
    (c, d), = [w for w in windows[2.0] if w[0] < -0.015 < w[1]]
    assert c < a - 5e-4 and b + 5e-4 < d
    assert c < -0.02 < d
