"""The fast engine's compiled step loop and compiled impact, against the reference step loop and
``Biped.impact``.

``Simulator.run`` with the fast engine runs every step in one kernel call (``run_steps``: the
integration, the statistics, the Coulomb impact and the new frame), or one step per call with the
run's carry (a step controller's runs, ``step_at_a_time``). The reference step loop
(``Simulator.reference_run``) sequences the same kernels in Python: all three must give the same
run bit for bit, outcome, reason and statistics included, whichever way the run ends. The compiled
impact (``sim.fast.compiled_impact``) solves the same KKT systems as ``Biped.impact`` by its own
Gaussian elimination: the same mode pairs and verdicts, numbers equal to round-off. The reference
engine's agreement with the fast one is tested in ``tests/test_fast_sim.py`` and
``tests/test_ground.py`` (both now run the compiled loop).
"""

import dataclasses
import math

import numpy as np
import pytest

from arcstudy.control.reference import configuration
from arcstudy.model.biped import CONTACT_MODES, Biped
from arcstudy.model.params import RobotParams
from arcstudy.sim.fast import compiled_impact
from arcstudy.sim.hybrid import Simulator, cycle_start_state

#: Round-off between LAPACK's solve and the kernel's elimination on these 7-11 unknowns, relative to
#: the velocity and impulse scales: measured <= 6e-14 over 3000 random impacts.
ROUND_OFF = 1e-12
#: The mode pairs a pre-impact single-support state can reach. The old stance foot is at rest
#: before the impact, so when the landing foot lifts (no impulse) the old stance foot keeps still
#: with no impulse, which "stick" is: (lift, lift) and (lift, slide) are never preferred.
REACHABLE = {("stick", "stick"), ("stick", "lift"), ("stick", "slide"), ("slide", "stick"),
             ("slide", "lift"), ("slide", "slide"), ("lift", "stick")}


def random_impacts(count, seed=7):
    """Pre-impact states in double support (the feet on level ground), random joint rates and
    friction coefficients per foot (inf or in [0, 2]): every reachable mode pair occurs."""
    rng = np.random.default_rng(seed)
    for _ in range(count):
        biped = Biped(RobotParams(radius=rng.uniform(0.0, 1.2)))
        step, torso = rng.uniform(0.06, 0.5), rng.uniform(-0.2, 0.2)
        q = configuration(np.array([step, torso, 0.8, 0.8]), -step / 2)
        dq = np.array([*rng.uniform(-3, 3, 4), rng.uniform(-3, -0.05)])
        mus = tuple(math.inf if rng.random() < 0.3 else rng.uniform(0.0, 2.0) for _ in range(2))
        yield biped, q, dq, mus


@pytest.mark.slow
def test_compiled_impact_is_biped_impact_in_every_mode_pair():
    chosen, no_pair = set(), 0
    for biped, q, dq, mus in random_impacts(1500):
        ref = biped.impact(q, dq, friction=mus)
        got = compiled_impact(biped, q, dq, mus)
        assert (got.modes, got.consistent, got.case, got.failure, got.admissible) == \
               (ref.modes, ref.consistent, ref.case, ref.failure, ref.admissible)
        assert got.reason == ref.reason
        scale_v = max(np.max(np.abs(ref.dqe_plus)), 1.0)
        scale_i = max(np.max(np.abs(ref.impulses)), 1.0)
        np.testing.assert_allclose(got.dqe_plus, ref.dqe_plus, rtol=0, atol=ROUND_OFF * scale_v)
        np.testing.assert_allclose(got.dq, ref.dq, rtol=0, atol=ROUND_OFF * scale_v)
        np.testing.assert_allclose(got.q, ref.q, rtol=0, atol=1e-15)
        np.testing.assert_allclose(got.impulses, ref.impulses, rtol=0, atol=ROUND_OFF * scale_i)
        np.testing.assert_allclose(got.contact_velocities, ref.contact_velocities, rtol=0,
                                   atol=ROUND_OFF * scale_v)
        # at the impact's energy scale: an impact that leaves little energy has little to compare
        assert got.kinetic_after == pytest.approx(ref.kinetic_after, rel=ROUND_OFF,
                                                  abs=ROUND_OFF * ref.kinetic_before)
        if got.consistent:
            # an inelastic impact never creates energy
            assert got.kinetic_after <= got.kinetic_before * (1 + 1e-12)
            chosen.add(got.modes)
        else:
            no_pair += 1
    assert chosen == REACHABLE
    assert no_pair > 0  # the fallback (held, or released) is exercised too


@pytest.mark.parametrize("mu", [math.inf, 0.8])
def test_compiled_impact_at_the_gaits_impacts(gaits, mu):
    """At the cycle's own pre-impact state (mu = inf: the held impact; 0.8: the landing foot's
    cone is binding at R = 0.5, so the verdict is close to the edge)."""
    g = gaits(0.5)
    sim = Simulator(g.biped, g.path, engine="fast", sample_rate=0.0, friction=mu)
    outcome, _, x_end, _ = sim.step(np.concatenate(cycle_start_state(g.biped, g.path, g.map.xi_c)))
    assert outcome == "touchdown"
    ref = g.biped.impact(x_end[:5], x_end[5:], friction=mu)
    got = sim.integrator.impact(x_end[:5], x_end[5:])
    assert (got.modes, got.consistent, got.reason) == (ref.modes, ref.consistent, ref.reason)
    np.testing.assert_allclose(got.dq, ref.dq, rtol=0, atol=ROUND_OFF * np.max(np.abs(ref.dq)))
    assert got.kinetic_after <= got.kinetic_before
    assert set(m for pair in got.consistent for m in pair) <= set(CONTACT_MODES)


def both_loops(g, q0, dq0, steps, record=True, ground=None, **kwargs):
    """(run_steps in one call, the reference loop over the same kernels); run_steps one step per
    call is checked against the first on the way."""
    compiled = Simulator(g.biped, g.path, engine="fast", **kwargs).run(q0, dq0, steps, record=record, ground=ground)
    stepwise = Simulator(g.biped, g.path, engine="fast", step_at_a_time=True, **kwargs).run(
        q0, dq0, steps, record=record, ground=ground)
    assert_same_run(compiled, stepwise)
    python = Simulator(g.biped, g.path, engine="fast", **kwargs).reference_run(q0, dq0, steps, record=record,
                                                                                ground=ground)
    return compiled, python


def assert_same_run(compiled, python):
    """Bit for bit: every step record (NaN where the Python loop has NaN), the trajectory, the
    final state, the status and reason and the evaluation count."""
    assert (compiled.status, compiled.reason) == (python.status, python.reason)
    assert len(compiled.steps) == len(python.steps)
    for a, b in zip(compiled.steps, python.steps):
        for field in dataclasses.fields(a):
            x, y = getattr(a, field.name), getattr(b, field.name)
            if isinstance(y, float) and math.isnan(y):
                assert math.isnan(x), field.name
            else:
                assert x == y, (a.step, field.name, x, y)
    assert list(compiled.trajectory) == list(python.trajectory)
    for column, values in python.trajectory.items():
        np.testing.assert_array_equal(compiled.trajectory[column], values, err_msg=column)
    for a, b in zip(compiled.final_state, python.final_state):
        np.testing.assert_array_equal(a, b)
    assert compiled.rhs_evaluations == python.rhs_evaluations


@pytest.mark.parametrize("radius", [0.0, 0.5, 0.8])
def test_compiled_loop_is_the_python_loop_on_the_cycle(gaits, radius):
    g = gaits(radius)
    q0, dq0 = cycle_start_state(g.biped, g.path, 1.1 * g.map.xi_c, h_error=[0.0, 2e-3, -1e-3, -2e-3],
                                dh_error=[0.0, 0.02, 0.0, 0.0])
    compiled, python = both_loops(g, q0, dq0, 4, sample_rate=100.0)
    assert compiled.status == "ok" and len(compiled.steps) == 4
    assert_same_run(compiled, python)


@pytest.mark.parametrize("case, expected", [
    ("too_slow", "rocked_back"),
    ("too_fast", "lift_off"),
    ("low_friction", "slip"),
    ("impact_friction", "impact_inadmissible"),
    ("swing_leg_long", "scuff"),
    ("short_budget", "no_touchdown"),
    ("step_up", "trip"),
    ("steps", "ok"),
    ("lifts_off_at_start", "lift_off"),
    ("deep_step_down", "fell_forward"),
    ("torque_free", None),
])
def test_compiled_loop_ends_every_run_as_the_python_loop(gaits, case, expected):
    """Each way a run ends (the cases of tests/test_simulation.py and tests/test_ground.py), with
    the same step, status and reason, and the same statistics of the failed step."""
    g = gaits(0.5)
    xi, h_error, kwargs, ground = g.map.xi_c, None, {}, None
    if case == "too_slow":
        xi = 0.9 * g.map.xi_min
    elif case == "too_fast":
        xi = 20.0 * g.map.xi_c
    elif case == "low_friction":
        kwargs["friction"] = 0.01
    elif case == "impact_friction":
        kwargs["friction"] = 0.5
    elif case == "swing_leg_long":
        h_error = [0, 0, 0, 0.01]
    elif case == "short_budget":
        kwargs["max_step_time"] = 0.05
    elif case == "step_up":
        ground = [0.1]
    elif case == "steps":
        # a 1 cm drop here (ground -0.01) starts the next stance at R_y = -19 N: a lift-off at once (D330)
        ground = [0.01, -0.005, 0.0, 0.005]
    elif case == "lifts_off_at_start":
        ground = [0.01, -0.01, 0.0, 0.005]
    elif case == "deep_step_down":
        ground = [-0.2]
    elif case == "torque_free":
        kwargs["torque_free"] = True
    q0, dq0 = cycle_start_state(g.biped, g.path, xi, h_error=h_error)
    compiled, python = both_loops(g, q0, dq0, 5, ground=ground, sample_rate=50.0, **kwargs)
    if expected is not None:
        assert compiled.status == expected, (compiled.status, compiled.reason)
    assert_same_run(compiled, python)


def test_compiled_loop_without_recording_has_the_recorded_runs_steps(gaits):
    """Recording changes which instants become rows, never the dynamics; the statistics agree to
    round-off (at a row the accelerations come from D's last row, elsewhere from the generated
    zero-dynamics row: the same equation, summed in another order)."""
    g = gaits(0.5)
    q0, dq0 = cycle_start_state(g.biped, g.path, g.map.xi_c)
    sim = Simulator(g.biped, g.path, engine="fast", sample_rate=100.0)
    recorded, bare = sim.run(q0, dq0, 3, record=True), sim.run(q0, dq0, 3, record=False)
    assert bare.trajectory == {} and len(recorded.trajectory["t"]) > 100
    for a, b in zip(bare.steps, recorded.steps):
        assert (a.t_start, a.duration, a.xi_pre, a.dth3_pre, a.impact_case, a.x_origin) == \
               (b.t_start, b.duration, b.xi_pre, b.dth3_pre, b.impact_case, b.x_origin)
        assert a.min_normal_force == pytest.approx(b.min_normal_force, rel=1e-12)
        assert a.max_friction_ratio == pytest.approx(b.max_friction_ratio, rel=1e-12)
        assert a.tracking_error == pytest.approx(b.tracking_error, rel=1e-6, abs=1e-14)


@pytest.mark.parametrize("ground", [[-0.02, 0.01, 0.0], [0.015, -0.01, -0.005, 0.0]])
def test_a_step_controlled_run_through_run_steps_is_the_reference_loop_s(gaits, ground):
    """A step controller re-times each step after a change of level: its run takes ``run_steps``
    one step per call, the controller choosing the path between calls; the reference loop, with
    a controller of its own, makes the same choices and the same run, bit for bit."""
    from arcstudy.analysis.stepping import StepController

    g = gaits(0.5)
    q0, dq0 = cycle_start_state(g.biped, g.path, g.map.xi_c)
    runs = []
    for reference in (False, True):
        sim = Simulator(g.biped, g.path, engine="fast", sample_rate=100.0,
                        step_control=StepController(g.biped, g.gait, g.path))
        runs.append((sim.reference_run if reference else sim.run)(q0, dq0, len(ground) + 1, ground=ground))
    compiled, python = runs
    assert compiled.status == "ok" and any(entry["retimed"] for entry in compiled.control)
    assert_same_run(compiled, python)
    assert compiled.control == python.control
