"""A step must start inside its admissible set, or fail there with its reason (D330).

Both integrators detect the stance limits as events: sign crossings of the normal force R_y, of the
friction cone's margin mu R_y - |R_x|, of th3' (rocking back). A limit that already fails at the
first instant of a step never crosses zero and was not seen: after a 2 cm step down at R = 0.75 the
new stance foot starts with R_y < 0 and the walk went on, where physically that foot lifts off at
once. The independent route here: the closed loop's ground reaction at that instant solved from the
model's D(q), H(q, q') and the CoM Jacobian J(q) alone (the tracking law's output equations and the
dynamics as one linear system for q'' and the torques, J' q' by a central difference of J along
q'), against what both engines record for the step.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from arcstudy.control.reference import H_0, H_Q
from arcstudy.model.biped import B
from arcstudy.model.params import GaitParams, RobotParams
from arcstudy.sim.hybrid import Simulator, cycle_start_state
from arcstudy.studies.common import prepare

ENGINES = ("fast", "reference")
#: R = 0.75, the paper's gains: a 2 cm step down lands with the new stance foot pulled off the ground.
RADIUS, DROP = 0.75, -0.02


def independent_reaction(g, gains, x) -> np.ndarray:
    """(R_x, R_y) [N] of the closed loop at the state x, from D, H and J only.

    Unknowns q'' (5) and the torques (4): D q'' - B tau = -H (the dynamics), and the outputs
    y = H_Q q + H_0 - h(th3) of the tracking law obey y'' = -Kp y - Kd y', i.e.
    H_Q q'' - h'(th3) th3'' = h''(th3) th3'^2 - Kp y - Kd y'. Then R = M (J q'' + J' q' + (0, g)).
    """
    biped, path = g.biped, g.path
    q, dq = np.asarray(x[:5], float), np.asarray(x[5:], float)
    th3, w = q[4], dq[4]
    D, H = biped.mass_matrix(q), biped.bias(q, dq)
    e = H_Q @ q + H_0 - path.h(th3)
    de = H_Q @ dq - path.h(th3, 1) * w
    a = np.zeros((9, 9))
    b = np.zeros(9)
    a[:5, :5], a[:5, 5:], b[:5] = D, -B, -H
    a[5:, :5] = H_Q
    a[5:, 4] -= path.h(th3, 1)
    b[5:] = path.h(th3, 2) * w * w - np.asarray(gains.kp) * e - np.asarray(gains.kd) * de
    ddq = np.linalg.solve(a, b)[:5]
    eps = 1e-6
    jdot_dq = (biped.com_jacobian(q + eps * dq) - biped.com_jacobian(q - eps * dq)) @ dq / (2.0 * eps)
    acc = biped.com_jacobian(q) @ ddq + jdot_dq
    return biped.total_mass * np.array([acc[0], acc[1] + biped.robot.gravity])


@pytest.fixture(scope="module")
def gait():
    return prepare(RobotParams(radius=RADIUS), GaitParams(), calibrate_xi=16.27)


def _sim(g, engine, **kwargs):
    return Simulator(g.biped, g.path, engine=engine, rtol=1e-8, atol=1e-8, sample_rate=0.0, **kwargs)


@pytest.mark.parametrize("reference_loop", [False, True])
def test_a_normal_force_below_zero_just_after_a_step_down_is_a_lift_off_at_once(gait, reference_loop):
    g = gait
    q0, dq0 = cycle_start_state(g.biped, g.path, g.map.xi_c)
    for engine in ENGINES:
        sim = _sim(g, engine)
        run_ = sim.reference_run if reference_loop else sim.run  # the compiled loop, or the reference loop
        landed = run_(q0, dq0, 1, record=False, ground=[DROP])
        assert landed.status == "ok"
        x_plus = np.concatenate(landed.final_state)
        reaction = independent_reaction(g, sim.gains, x_plus)
        assert reaction[1] < -0.05 * g.biped.total_mass * g.biped.robot.gravity  # clearly below zero
        run = run_(q0, dq0, 5, record=False, ground=[DROP])
        assert run.status == "lift_off" and len(run.steps) == 2, (engine, run.status, run.reason)
        last = run.steps[-1]
        assert last.duration == 0.0 and "at the step's start" in run.reason
        # what the simulator records for the step is the reaction at its one instant
        assert last.min_normal_force == pytest.approx(reaction[1], rel=1e-6)
        assert last.th3_pre == x_plus[4]


def test_a_ground_reaction_outside_the_friction_cone_at_the_start_is_a_slip_at_once(gait):
    """The cycle's start with a friction coefficient below its |R_x| / R_y there: slip at t = 0, not
    a step that goes on until the ratio crosses mu again 0.52 s later (what the crossing test found)."""
    g = gait
    q0, dq0 = cycle_start_state(g.biped, g.path, g.map.xi_c)
    x0 = np.concatenate([q0, dq0])
    reaction = independent_reaction(g, _sim(g, "reference").gains, x0)
    assert reaction[1] > 0
    ratio = abs(reaction[0]) / reaction[1]
    mu = 0.95 * ratio
    for engine in ENGINES:
        run = _sim(g, engine, friction=mu).run(q0, dq0, 3, record=False)
        assert run.status == "slip" and len(run.steps) == 1, (engine, run.status, run.reason)
        assert run.steps[0].duration == 0.0 and "at the step's start" in run.reason
        assert run.steps[0].min_normal_force == pytest.approx(reaction[1], rel=1e-6)
    # just inside the cone the same start is admissible: the step is walked
    run = _sim(g, "fast", friction=1.05 * ratio).run(q0, dq0, 1, record=False)
    assert run.steps[0].duration > 0.1


def test_a_start_rolling_backward_is_rocked_back_at_once(gait):
    """th3' > 0 at the start (the cycle's start with its rates reversed): the step is rocked back
    at t = 0; a crossing of th3' upward never comes, so it used to roll back until a lift-off."""
    g = gait
    q0, dq0 = cycle_start_state(g.biped, g.path, g.map.xi_c)
    back = -0.2 * np.asarray(dq0)
    assert back[4] > 0
    x = np.concatenate([q0, back])
    assert independent_reaction(g, _sim(g, "reference").gains, x)[1] > 0  # not a lift-off first
    for engine in ENGINES:
        run = _sim(g, engine).run(q0, back, 3, record=False)
        assert run.status == "rocked_back" and run.steps[0].duration == 0.0, (engine, run.status, run.reason)
        assert "th3' > 0 at the step's start" in run.reason


def test_an_admissible_start_is_walked_as_before(gait):
    """Level ground from the cycle: every step's start has R_y > 0 (the independent reaction), and
    the check ends none of them; the cycle's start ratio |R_x| / R_y is well inside a friction of 1."""
    g = gait
    q0, dq0 = cycle_start_state(g.biped, g.path, g.map.xi_c)
    sim = _sim(g, "fast")
    run = sim.run(q0, dq0, 4, record=False)
    assert run.status == "ok" and all(s.duration > 0.3 for s in run.steps)
    for x in (np.concatenate([q0, dq0]), np.concatenate(run.final_state)):
        reaction = independent_reaction(g, sim.gains, x)
        assert reaction[1] > 0 and abs(reaction[0]) < reaction[1]
    assert math.isfinite(run.steps[-1].xi_pre)
