"""The energy measures (issue 20), each checked by a route independent of how it is computed:
energy balance of the step and of the impact, the electrical model's lossless limit, a constructed
transfer of energy between the knees, and the full-order simulation."""

import math

import numpy as np
import pytest

from arcstudy.analysis.energy import Actuator, Actuators, sampled_works
from arcstudy.analysis.limits import cycle_energy, stance_limits
from arcstudy.control.reference import path_inertia
from arcstudy.model.params import GaitParams, RobotParams
from arcstudy.sim.hybrid import Simulator, cycle_start_state
from arcstudy.studies.common import prepare
from arcstudy.studies.options import ActuatorOptions


def _energy(g, q, dq):
    return float(sum(g.biped.energy(q, dq)))


def _state(g, th3, xi):
    """The state on the path at th3 with zero-dynamics energy xi."""
    w = -math.sqrt(2.0 * xi) / path_inertia(g.biped, g.path, th3)
    return g.path.q(th3), g.path.dq_dth3(th3) * w


@pytest.fixture(scope="module", params=[0.0, 0.5])
def gait(request):
    return prepare(RobotParams(radius=request.param), GaitParams(), calibrate_xi=16.27)


def test_positive_minus_negative_is_the_energy_change_and_the_impact_loss(gait):
    g, pm = gait, gait.map
    works = stance_limits(g.biped, g.path, pm, pm.xi_c, points=4001).works()
    net = works["work_positive"] - works["work_negative"]
    assert net == pytest.approx(works["work_net"], rel=1e-9)
    # the step: energy at its end (pre-impact, xi_c) minus at its start (post-impact)
    q_i, dq_i = _state(g, g.path.th3_i, pm.delta_sigma ** 2 * pm.xi_c)
    q_f, dq_f = _state(g, g.path.th3_f, pm.xi_c)
    change = _energy(g, q_f, dq_f) - _energy(g, q_i, dq_i)
    assert net == pytest.approx(change, rel=2e-4)
    # on the cycle that change is what the impact takes, from the impact map itself
    imp = g.biped.impact(q_f, dq_f)
    loss = _energy(g, q_f, dq_f) - _energy(g, imp.q, imp.dq)
    assert loss > 0
    assert net == pytest.approx(loss, rel=2e-3)


def test_off_the_cycle_the_net_work_is_the_energy_change(gait):
    g, pm = gait, gait.map
    xi_pre = 1.3 * pm.xi_c
    works = stance_limits(g.biped, g.path, pm, xi_pre, points=4001).works()
    q_i, dq_i = _state(g, g.path.th3_i, pm.delta_sigma ** 2 * xi_pre)
    q_f, dq_f = _state(g, g.path.th3_f, float(pm.zd.xi(g.path.th3_f, pm.delta_sigma ** 2 * xi_pre)))
    change = _energy(g, q_f, dq_f) - _energy(g, q_i, dq_i)
    assert works["work_positive"] - works["work_negative"] == pytest.approx(change, rel=2e-4)


def test_lossless_motors_give_the_net_mechanical_work(gait):
    g, pm = gait, gait.map
    lossless = Actuators(Actuator(0.05, 0.0, 1000.0, 1.0), Actuator(0.05, 0.0, 100.0, 1.0), regeneration=1.0)
    works = stance_limits(g.biped, g.path, pm, pm.xi_c, points=4001).works(lossless)
    assert works["work_electrical"] == pytest.approx(works["work_net"], rel=1e-9)
    # no regeneration: the motors pay the positive work only; winding resistance only adds
    no_regen = Actuators(lossless.knee, lossless.hip, regeneration=0.0)
    assert stance_limits(g.biped, g.path, pm, pm.xi_c, points=4001).works(no_regen)["work_electrical"] == \
        pytest.approx(works["work_positive"], rel=1e-9)
    default = stance_limits(g.biped, g.path, pm, pm.xi_c, points=4001).works(ActuatorOptions().to_model())
    assert default["work_electrical"] > works["work_positive"]


def test_energy_moved_between_the_knees():
    """One knee delivers what the other absorbs (hips idle): the robot's energy does not change,
    eq. 61 sees nothing, per actuator it is the moved energy twice, positive work once."""
    t = np.linspace(0.0, 0.6, 6001)
    moved_power = 3.0 * np.sin(np.pi * t / 0.6) ** 2      # >= 0 [W]
    moved = float(np.trapezoid(moved_power, t))           # the energy moved [J]
    force = np.full_like(t, 180.0)                        # the stance knee holds the weight [N]
    rates = np.array([moved_power / force, -moved_power / force, 0 * t, 0 * t])
    torques = np.array([force, force, 0 * t, 0 * t])
    works = sampled_works(t, rates, torques, None)
    assert works["work_total_power"] == pytest.approx(0.0, abs=1e-12)
    assert works["work_actuator_abs"] - works["work_total_power"] == pytest.approx(2 * moved, rel=1e-12)
    assert works["work_positive"] == pytest.approx(moved, rel=1e-12)
    assert works["work_positive_knee1"] == pytest.approx(moved, rel=1e-12)
    assert works["work_negative_knee2"] == pytest.approx(moved, rel=1e-12)
    # holding 180 N costs Joule losses even where nothing moves
    motors = ActuatorOptions().to_model()
    held = sampled_works(t, 0 * rates, torques, motors)
    knee = motors.knee
    joule = 2 * 0.6 * knee.resistance * (180.0 / knee.ratio / knee.torque_constant) ** 2
    assert held["work_electrical"] == pytest.approx(joule, rel=1e-9)


def test_every_row_per_actuator_is_at_least_the_total(gait):
    g, pm = gait, gait.map
    for xi in (pm.xi_c, 1.2 * pm.xi_c, 1.5 * pm.xi_c):
        works = stance_limits(g.biped, g.path, pm, xi, points=2001).works()
        assert works["work_actuator_abs"] >= works["work_total_power"] >= abs(works["work_net"])
        assert works["work_actuator_abs"] == pytest.approx(works["work_positive"] + works["work_negative"], rel=1e-12)


def test_paper_measure_unchanged_and_columns_consistent(gait):
    g, pm = gait, gait.map
    row = cycle_energy(g.biped, g.path, pm, pm.xi_c)
    lim = stance_limits(g.biped, g.path, pm, pm.xi_c, points=4001)
    assert row["cost_of_transport"] == lim.work_abs / (lim.weight * lim.step_length)  # Fig. 12's number
    assert row["energy_measure"] == "total_power"
    other = cycle_energy(g.biped, g.path, pm, pm.xi_c, measure="positive_work", regeneration=0.5)
    assert other["cost_of_transport"] == pytest.approx(
        (other["work_positive"] - 0.5 * other["work_negative"]) / (lim.weight * lim.step_length), rel=1e-12)


@pytest.mark.slow
def test_simulated_step_has_the_analytic_works():
    g = prepare(RobotParams(radius=0.5), GaitParams(), calibrate_xi=16.27)
    sim = Simulator(g.biped, g.path, engine="reference", sample_rate=5000.0)
    result = sim.run(*cycle_start_state(g.biped, g.path, g.map.xi_c), steps=1, record=True)
    traj = result.trajectory
    rates = np.array([traj[f"dq_{n}"] for n in ("l1", "l2", "th1", "th2")])
    torques = np.array([traj[f"torque_{n}"] for n in ("knee1", "knee2", "hip1", "hip2")])
    simulated = sampled_works(traj["t"], rates, torques, ActuatorOptions().to_model())
    analytic = stance_limits(g.biped, g.path, g.map, g.map.xi_c, points=8001).works(ActuatorOptions().to_model())
    for name in ("work_actuator_abs", "work_total_power", "work_positive", "work_negative", "work_electrical"):
        assert simulated[name] == pytest.approx(analytic[name], rel=1e-3), name
