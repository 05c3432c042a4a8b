"""Ground that is not flat: both engines, the energy a step down releases, the falls it names.

Each step k lands on flat ground at height ``ground[k]`` above its stance foot's ground; the frame
moves with the stance foot, so only the touchdown level, the trip checks and the records change.
"""

import dataclasses
import math

import numpy as np
import pytest

from arcstudy.declare import as_rows
from arcstudy.model.params import GaitParams, RobotParams
from arcstudy.sim.hybrid import cycle_start_state, simulator_class

JOINTS = ("l1", "l2", "th1", "th2", "th3")
ACTUATED = (("l1", "knee1"), ("l2", "knee2"), ("th1", "hip1"), ("th2", "hip2"))


def on_cycle(g):
    return cycle_start_state(g.biped, g.path, g.map.xi_c)


@pytest.mark.parametrize("radius", [0.0, 0.5])
# a drop of 1 cm at R = 0.5 lifts the next stance foot off at once (D330): the drops here are 6 mm
@pytest.mark.parametrize("ground", [[0.01], [-0.006], [0.0, 0.01, -0.006]])
@pytest.mark.slow
def test_both_engines_agree_on_steps_up_and_down(gaits, radius, ground):
    """The tolerance of the flat-ground agreement test (tests/test_fast_sim.py): 1e-8; measured
    ~1e-13 in xi, durations and th3 at impact. After a step the robot is off the path (the step
    ends away from th3_f) and the tracking brings it back to the cycle."""
    g = gaits(radius)
    runs = [simulator_class(engine)(g.biped, g.path, sample_rate=0.0).run(*on_cycle(g), 5, record=False,
                                                                          ground=ground)
            for engine in ("fast", "reference")]
    fast, ref = runs
    assert fast.status == ref.status == "ok", (fast.reason, ref.reason)
    for res in runs:
        assert [s.ground_height for s in res.steps] == ground + [0.0] * (5 - len(ground))
        assert [s.y_origin for s in res.steps] == pytest.approx(np.concatenate([[0.0], np.cumsum(
            [s.ground_height for s in res.steps])[:-1]]), abs=1e-15)
    for name in ("xi_pre", "duration", "th3_pre", "dth3_pre"):
        np.testing.assert_allclose([getattr(s, name) for s in fast.steps], [getattr(s, name) for s in ref.steps],
                                   rtol=1e-8, err_msg=name)
    np.testing.assert_allclose([s.x_origin for s in fast.steps], [s.x_origin for s in ref.steps],
                               rtol=1e-8, atol=1e-10)
    # the changed level moves the impact off th3_f, so the next step starts off the path ...
    changed = next(k for k, h in enumerate(ground) if h != 0.0)
    assert abs(fast.steps[changed].th3_pre - g.path.th3_f) > 1e-3
    assert fast.steps[changed + 1].tracking_error > 1e-4
    # ... and on level ground it is back on it within a step (D13: errors decay by ~1e-6 in 0.35 s)
    assert fast.steps[-1].tracking_error < 1e-6


def test_a_step_down_releases_m_g_h(gaits):
    """Energy balance over the step that lands |h| lower and the next (R = 0.5, fast engine).

    Kinetic energy before the next impact, with the impact loss of the step down added back and the
    actuators' work (trapezoid of q'ᵀ B Γ over 4 kHz samples) taken off, exceeds the flat-ground
    value by M g |h|: the robot ends both runs in the same configuration relative to its stance
    foot, |h| lower. Measured: 4e-6 to 1.2e-5 relative for |h| = 5 mm to 2 cm (at 16 kHz 8e-7,
    so the residual is the quadrature's); asserted 1e-4. Drops of 5 and 8 mm: from 9 mm to 2.5 cm the
    next stance foot lifts off at once (D330).
    """
    g = gaits(0.5)
    biped = g.biped

    def gain(ground):
        res = simulator_class("fast")(g.biped, g.path, sample_rate=4000.0, rtol=1e-12, atol=1e-12).run(
            *on_cycle(g), 3, ground=ground)
        assert res.status == "ok", res.reason
        tr = res.trajectory
        step = tr["step"].astype(int)
        q = np.stack([tr[f"q_{n}"] for n in JOINTS], 1)
        dq = np.stack([tr[f"dq_{n}"] for n in JOINTS], 1)
        power = sum(tr[f"dq_{n}"] * tr[f"torque_{m}"] for n, m in ACTUATED)

        def kinetic(i):
            return biped.energy(q[i], dq[i])[0]

        first = [np.flatnonzero(step == k)[0] for k in range(3)]
        last = [np.flatnonzero(step == k)[-1] for k in range(3)]
        work = [np.trapezoid(power[step == k], tr["t"][step == k]) for k in range(3)]
        impact_loss = kinetic(last[1]) - kinetic(first[2])
        assert impact_loss > 0.0  # impacts never create energy
        return kinetic(last[2]) + impact_loss - work[1] - work[2] - kinetic(first[1])

    flat = gain([0.0])
    for h in (-0.005, -0.008):
        released = biped.total_mass * biped.robot.gravity * abs(h)
        assert gain([0.0, h]) - flat == pytest.approx(released, rel=1e-4)


@pytest.mark.parametrize("engine", ["reference", "fast"])
@pytest.mark.parametrize("ground, expected, words", [
    ([0.1], "trip", "at th3 = 0"),                   # 10 cm up: the foot clears 3 cm at mid-step
    ([-0.2], "fell_forward", "turned upward"),      # 20 cm down: the extended path never gets there
])
def test_each_ground_failure_is_named(gaits, engine, ground, expected, words):
    g = gaits(0.5)
    res = simulator_class(engine)(g.biped, g.path, sample_rate=0.0).run(*on_cycle(g), 3, record=False,
                                                                        ground=ground)
    assert res.status == expected, (res.status, res.reason)
    assert words in res.reason
    assert len(res.steps) == 1 and res.steps[0].status == expected and math.isnan(res.steps[0].xi_pre)


@pytest.mark.parametrize("engine", ["reference", "fast"])
@pytest.mark.slow
def test_level_ground_lists_give_the_flat_results_bitwise(gaits, engine):
    g = gaits(0.5)
    q0, dq0 = cycle_start_state(g.biped, g.path, 1.1 * g.map.xi_c, h_error=[0.0, 2e-3, -1e-3, -2e-3])
    runs = [simulator_class(engine)(g.biped, g.path, sample_rate=50.0).run(q0, dq0, 2, ground=ground)
            for ground in (None, [], [0.0] * 2, [0.0] * 5)]
    first = runs[0]
    for res in runs[1:]:
        assert [dataclasses.astuple(s) for s in res.steps] == [dataclasses.astuple(s) for s in first.steps]
        for column, values in first.trajectory.items():
            np.testing.assert_array_equal(res.trajectory[column], values)


def test_the_simulation_study_takes_a_ground_profile():
    """``simulation.ground: [-0.006]``: one step down of 6 mm (1 cm lifts off at once at R = 0.5, D330),
    recorded per step."""
    from arcstudy.studies.simulation import point as simulation
    from arcstudy.studies.simulation.options import SimulationOptions

    opts = SimulationOptions(steps=3, sample_rate=0.0, ground=(-0.006,))
    rows = as_rows(simulation.run_point(RobotParams(radius=0.5), GaitParams(), opts)["simulation"])
    assert [r["status"] for r in rows] == ["ok"] * 3
    assert [r["ground_height"] for r in rows] == [-0.006, 0.0, 0.0]
    assert [r["y_origin"] for r in rows] == [0.0, -0.006, -0.006]
    assert rows[0]["th3_pre"] < rows[1]["th3_pre"] - 1e-3  # the foot came down later in the step
