"""Falls named for what happened: contact inequalities found between the integrator's samples,
grazes told from trips, a fall forward told from a lift-off; both engines agree on each.

The independent route for a dip: scipy's ``solve_ivp`` with the normal force as a plain
sign-change event (what both engines did before) steps over the dip that the root-finding on the
dense output finds, and the closed loop integrated on past the root shows the normal force coming
back above zero within one integration step.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from arcstudy.control.tracking import Gains
from arcstudy.model.params import GaitParams, RobotParams
from arcstudy.sim.ground import GroundLevels
from arcstudy.sim.hybrid import Simulator, cycle_start_state
from arcstudy.studies.step_height import point as step_height
from arcstudy.studies.common import prepare
from arcstudy.studies.step_height.options import StepHeightOptions

#: Kp 400 / Kd 40 on every output (the issue's low gains) [s^-2, s^-1].
SOFT = Gains(kp=(400.0,) * 4, kd=(40.0,) * 4)
#: R = 0.8, a drop of DROP: the step after it dips below zero normal force between two accepted
#: steps (found with the sampled minimum of the old code: -4.1 N while the run reported ok).
DROP = -0.0593


@pytest.fixture(scope="module")
def dip_case():
    g = prepare(RobotParams(radius=0.8), GaitParams(), calibrate_xi=16.27)
    q0, dq0 = cycle_start_state(g.biped, g.path, g.map.xi_c)
    runs = {engine: Simulator(g.biped, g.path, gains=SOFT, engine=engine, rtol=1e-8, atol=1e-8,
                              sample_rate=0.0).run(q0, dq0, 3, record=False, ground=[DROP])
            for engine in ("fast", "reference")}
    return g, q0, dq0, runs


def test_a_brief_dip_of_the_normal_force_between_two_accepted_steps_is_a_lift_off(dip_case):
    g, q0, dq0, runs = dip_case
    fast, reference = runs["fast"], runs["reference"]
    assert fast.status == reference.status == "lift_off", (fast.reason, reference.reason)
    assert len(fast.steps) == len(reference.steps)
    a, b = fast.steps[-1], reference.steps[-1]
    assert a.duration == pytest.approx(b.duration, abs=1e-7)
    assert a.th3_pre == pytest.approx(b.th3_pre, abs=1e-7)
    # the state where it ended: zero normal force, on the step after the drop
    sim = Simulator(g.biped, g.path, gains=SOFT, engine="fast", rtol=1e-8, atol=1e-8, sample_rate=0.0)
    start = sim.run(q0, dq0, len(fast.steps) - 1, record=False, ground=[DROP])
    x_start = np.concatenate(start.final_state)
    levels = GroundLevels(takeoff=-DROP if len(fast.steps) == 2 else 0.0, landing=0.0)
    outcome, _, x_event, pieces = sim.step(x_start, 0.0, levels)
    assert outcome == "lift_off"
    assert abs(sim.closed_loop(x_event[:5], x_event[5:])[2][1]) < 1e-6 * g.biped.total_mass * 9.81
    t_event = pieces[-1].t[-1]
    # the old rule, a sign change of R_y at the ends of solve_ivp's accepted steps, misses it
    def normal_force(_t, x):
        return sim.closed_loop(x[:5], x[5:])[2][1]
    normal_force.terminal, normal_force.direction = True, -1
    plain = solve_ivp(lambda t, x: sim.rhs(t, x), (0.0, t_event + 0.02), x_start, method="DOP853",
                      rtol=1e-8, atol=1e-8, events=[normal_force], dense_output=True)
    assert len(plain.t_events[0]) == 0 or plain.t_events[0][0] > t_event + 1e-3
    # ... because the dip lies inside one accepted step whose both ends have R_y > 0
    inside = np.searchsorted(plain.t, t_event)
    t_lo, t_hi = plain.t[inside - 1], plain.t[inside]
    assert normal_force(t_lo, plain.y[:, inside - 1]) > 0 and normal_force(t_hi, plain.y[:, inside]) > 0
    dense = np.linspace(t_lo, t_hi, 201)
    values = np.array([normal_force(t, plain.sol(t)) for t in dense])
    assert values.min() < 0  # the dip, on scipy's own dense output
    assert 0 < dense[np.argmax(values < 0)] - t_event < (t_hi - t_lo)


def _first_fall(gait, scale: float, steps: int = 60):
    """The status and pre-strike state of the first failed step of the passive walker started at
    the gait with its stance rate scaled by ``scale`` ("ok", None when none fails)."""
    from arcstudy.analysis.passive import step_map

    s = np.array(gait.state, dtype=float)
    s[1] *= scale
    for _ in range(steps):
        step = step_map(gait.params, s)
        if not step.ok:
            return step.status, step.pre
        s = step.next
    return "ok", None


@pytest.mark.parametrize("radius", [0.0, 0.3])
def test_the_passive_walker_beyond_its_basin_falls_forward_not_by_lift_off(radius):
    # The observation: beyond both basin edges the walker's normal force turns negative with
    # its stance leg far past the normal (-0.85 rad at R = 0) and the swing leg never ahead of it:
    # the integrator stops at the lift-off, but what happened is a fall forward.
    from arcstudy.analysis.passive import basin_edges, gait_at
    from arcstudy.model.passive import PassiveParams

    gait = gait_at(PassiveParams(radius=radius, slope=0.01))
    low, high = basin_edges(gait, 50)
    for scale in (low - 0.01, high + 0.01):
        status, pre = _first_fall(gait, scale)
        assert status == "fell_forward", (scale, status)
        assert pre[0] < -0.5 and pre[0] + pre[1] < 0  # far past the normal, the swing leg never ahead


def test_a_drop_deeper_than_the_leg_reaches_is_a_fall_forward_in_both_engines(gaits):
    g = gaits(0.5)
    q0, dq0 = cycle_start_state(g.biped, g.path, g.map.xi_c)
    runs = [Simulator(g.biped, g.path, engine=engine, sample_rate=0.0).run(q0, dq0, 2, record=False, ground=[-0.1])
            for engine in ("fast", "reference")]
    for run in runs:
        assert run.status == "fell_forward", run.reason
        assert run.steps[-1].th3_pre < g.path.th3_f
        assert "turned upward" in run.reason and "falls forward" in run.reason
    assert runs[0].steps[-1].duration == pytest.approx(runs[1].steps[-1].duration, abs=1e-8)


def test_with_a_scuff_allowance_the_step_down_limit_is_the_one_without_the_graze_rule():
    """Kp 400 / Kd 40 at R = 0.5: strictly, a graze of the trailing foot (microns deep) sets the
    step-down limit and is named ``scuff`` with its depth and duration; with a 1 mm allowance the
    limit is the one found with the graze rule switched off (a 4.9 cm tolerance), ~8 mm lower."""
    common = dict(kp=(400.0,) * 4, kd=(40.0,) * 4, survive_steps=10, tolerance=5e-4)
    robot = RobotParams(radius=0.5)
    row = step_height.run_point(robot, GaitParams(), StepHeightOptions(**common))["step_height"][0]
    off = step_height.run_point(robot, GaitParams(), StepHeightOptions(**common, scuff_tolerance=0.049))["step_height"][0]
    assert row["step_down_failure"] == "scuff"
    assert 0 < row["step_down_scuff_depth"] < 1e-3 and 0 < row["step_down_scuff_duration"] < 0.1
    # the fall beyond is no graze either way (which of rocked_back and lift_off comes first there
    # depends on the bracket: they lie within a bisection step of each other at R = 0.5)
    assert "scuff" not in (off["step_down_failure"], row["step_down_failure_allowed"])
    assert abs(row["step_down_max_allowed"] - off["step_down_max"]) <= common["tolerance"], (row, off)
    assert row["step_down_max_allowed"] > row["step_down_max"] + 5e-3
    # the step up ends at the riser (trip), which no allowance changes
    assert row["step_up_failure"] == "trip" and row["step_up_max_allowed"] == row["step_up_max"]


def _min_normal_force(sim, x0, th3_end: float, rate: float = 10000.0) -> float:
    """The lowest normal force of one single-support phase from x0 until th3 falls to ``th3_end``,
    integrated by scipy's DOP853 without any contact event and sampled densely (``rate`` [Hz])."""
    def end(_t, x):
        return x[4] - th3_end
    end.terminal, end.direction = True, -1
    sol = solve_ivp(sim.rhs, (0.0, 2.0), x0, method="DOP853", rtol=1e-10, atol=1e-10, events=[end], dense_output=True)
    ts = np.linspace(0.0, sol.t[-1], max(int(sol.t[-1] * rate), 2))
    return min(sim.closed_loop(x[:5], x[5:])[2][1] for x in sol.sol(ts).T)


@pytest.mark.parametrize("radius", [0.5, 0.8])
def test_at_the_papers_gains_the_step_down_limit_is_the_dense_scans_edge_of_the_normal_force(radius):
    """The paper's gains: the step-down limit (lift-off beyond it) lies within 0.5 mm of the
    smallest drop after which a dense scan of the normal force, with no event at all, finds it
    below zero in the drop's step or the next one, the first instant of the next one included
    (D330). Every drop below that edge is scanned (1 mm apart, 0.25 mm near the limit), since the
    fate is not monotone: at R = 0.8, drops of about 0.8-2.5 cm start the next stance with R_y < 0
    while 3 cm does not (3.72 cm was the limit when only crossings were seen, issue 22)."""
    options = StepHeightOptions(survive_steps=3, tolerance=1e-4, max_height=0.05)
    robot = RobotParams(radius=radius)
    row = step_height.run_point(robot, GaitParams(), options)["step_height"][0]
    assert row["status"] == "ok" and row["step_down_failure"] == "lift_off", row
    g = prepare(robot, GaitParams(), calibrate_xi=16.27)
    sim = step_height.make_simulator(g, options)
    q0, dq0 = cycle_start_state(g.biped, g.path, g.map.xi_c)
    x0 = np.concatenate([q0, dq0])
    at_start = {}

    def dips(drop: float) -> bool:
        first = sim.run(q0, dq0, 1, record=False, ground=[-drop])
        if first.status != "ok" or _min_normal_force(sim, x0, first.steps[0].th3_pre) <= 0:
            return True
        x_plus = np.concatenate(first.final_state)
        at_start[drop] = sim.closed_loop(x_plus[:5], x_plus[5:])[2][1]
        return _min_normal_force(sim, x_plus, g.path.th3_f) <= 0

    limit = row["step_down_max"]
    coarse = np.arange(1e-3, limit - 1e-3, 1e-3)
    fine = np.arange(max(limit - 1e-3, 2.5e-4), limit + 1.05e-3, 2.5e-4)
    assert not any(dips(h) for h in coarse)
    edge = next(h for h in fine if dips(h))
    assert not dips(fine[0])
    assert abs(edge - limit) <= 5e-4, (edge, limit)
    # the edge is set by the first instant of the step after the drop: its normal force is the
    # lowest there (a lift-off at once, which a crossing test never saw)
    assert at_start[edge] <= 0 < at_start[fine[0]], (at_start[edge], at_start[fine[0]])
