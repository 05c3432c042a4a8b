"""The full-order hybrid simulation against the analytic map, and its named failures."""

import math

import numpy as np
import pytest

from arcstudy.analysis.limits import cycle_energy
from arcstudy.analysis.floquet import floquet_multipliers
from arcstudy.sim.hybrid import Simulator, cycle_start_state, simulator_class
from arcstudy.studies.common import prepare
from arcstudy.model.params import GaitParams, RobotParams

XI_TABLE2 = 16.27  # the paper's common xi_c for Table 2 and Figs 8-12
#: Steps of the perturbed-start simulations (20 before: the same checks hold at 8, in 2/5 of the time).
PERTURBED_STEPS = 8


def calibrated(radius, **gait):
    return prepare(RobotParams(radius=radius), GaitParams(**gait), calibrate_xi=XI_TABLE2)


@pytest.mark.parametrize("radius", [0.0, 0.5, 0.8])
@pytest.mark.slow
def test_simulation_follows_the_analytic_map_from_a_perturbed_start(radius):
    """PERTURBED_STEPS steps from xi 10 % above the cycle and off the path in all four outputs (the reference
    engine: the map is predicted step by step, the perturbation gone after the first step, and the
    approach to the cycle is delta2 per step; 8 steps show each as 20 did, in 2/5 of the time)."""
    g = calibrated(radius)
    sim = Simulator(g.biped, g.path, engine="reference", sample_rate=0.0)
    q0, dq0 = cycle_start_state(g.biped, g.path, 1.1 * g.map.xi_c,
                                h_error=[0.0, 2e-3, -1e-3, -2e-3], dh_error=[0.0, 0.02, 0.0, 0.0])
    res = sim.run(q0, dq0, PERTURBED_STEPS, record=False)
    assert res.status == "ok", res.reason
    xi = np.array([r.xi_pre for r in res.steps])
    predicted = g.map.step(xi[:-1])
    np.testing.assert_allclose(xi[1:], predicted, rtol=1e-3)
    assert max(r.tracking_error for r in res.steps[1:]) < 1e-3
    # the perturbation decays within the first step; afterwards tracking is at round-off
    assert max(r.tracking_error for r in res.steps[2:]) < 1e-6
    # and xi approaches the cycle as delta2^k
    deviation = np.abs(xi - g.map.xi_c)
    assert len(xi) == PERTURBED_STEPS
    assert deviation[-1] <= deviation[1] * g.map.delta2 ** (PERTURBED_STEPS - 2) * 1.01


@pytest.mark.parametrize("engine, residual, agreement, others_bound", [
    pytest.param("reference", 1e-9, 1e-3, 1e-3, marks=pytest.mark.slow),  # the 1e-3
    ("fast", 1e-11, 1e-6, 1e-5),      # events refined to round-off: measured ~3e-9 and ~3e-8
])
def test_zero_dynamics_floquet_multiplier_is_delta2_and_the_others_vanish(engine, residual, agreement,
                                                                          others_bound):
    """Central differences (eps = 1e-6) of the full-order step map at the cycle, R = 0.5."""
    g = calibrated(0.5)
    sim = simulator_class(engine)(g.biped, g.path, sample_rate=0.0, rtol=1e-12, atol=1e-12,
                                  ground_tolerance=1e-4)
    x_star = np.concatenate(cycle_start_state(g.biped, g.path, g.map.xi_c))
    fr = floquet_multipliers(sim, x_star, g.map.delta2)
    assert fr.fixed_point_residual < residual
    zd = fr.multipliers[fr.zero_dynamics_index]
    assert abs(zd.imag) < 1e-9
    assert abs(zd - g.map.delta2) < agreement
    others = np.delete(np.abs(fr.multipliers), fr.zero_dynamics_index)
    assert others.max() < others_bound  # measured ~1e-8 with the default gains


def test_torque_free_simulator_conserves_energy():
    """No torques and no impacts: the simulator's own integration keeps T + V constant."""
    g = calibrated(0.5)
    sim = Simulator(g.biped, g.path, engine="reference", sample_rate=0.0, torque_free=True, rtol=1e-11, atol=1e-11)
    q0, dq0 = cycle_start_state(g.biped, g.path, g.map.xi_c)
    outcome, _, _, pieces = sim.step(np.concatenate([q0, dq0]))
    energies = []
    for piece in pieces:
        for t in np.linspace(piece.t[0], piece.t[-1], 50):
            x = piece.sol(t)
            energies.append(sum(g.biped.energy(x[:5], x[5:])))
    energies = np.array(energies)
    assert pieces[-1].t[-1] > 0.05  # something happened before the run stopped (outcome: %s)
    assert np.max(np.abs(energies - energies[0])) < 1e-7


def start(g, xi):
    return cycle_start_state(g.biped, g.path, xi)


@pytest.mark.parametrize("engine", ["reference", "fast"])
@pytest.mark.parametrize("case, expected", [
    ("too_slow", "rocked_back"),
    ("too_fast", "lift_off"),
    ("low_friction", "slip"),
    ("impact_friction", "impact_inadmissible"),
    ("swing_leg_long", "scuff"),        # grazes the ground it leaves
    ("short_budget", "no_touchdown"),   # no touchdown within max_step_time
])
@pytest.mark.slow
def test_each_failure_is_named(case, expected, engine):
    """Each reason, from a case built to trigger it, with both engines; a failure is a result,
    never an exception."""
    g = calibrated(0.5)
    kwargs, q0, dq0 = {}, *start(g, g.map.xi_c)
    if case == "too_slow":
        q0, dq0 = start(g, 0.9 * g.map.xi_min)
    elif case == "too_fast":
        q0, dq0 = start(g, 20.0 * g.map.xi_c)
    elif case == "low_friction":
        kwargs["friction"] = 0.01
    elif case == "impact_friction":
        kwargs["friction"] = 0.5  # the stance foot needs ~0.06, the landing impact ~0.9
    elif case == "swing_leg_long":
        q0, dq0 = cycle_start_state(g.biped, g.path, g.map.xi_c, h_error=[0, 0, 0, 0.01])
    elif case == "short_budget":
        kwargs["max_step_time"] = 0.05
    sim = simulator_class(engine)(g.biped, g.path, sample_rate=0.0, **kwargs)
    res = sim.run(q0, dq0, 3, record=False)
    assert res.status == expected, (res.status, res.reason)
    assert res.reason
    assert res.steps and res.steps[-1].status == expected
    if expected != "impact_inadmissible":
        assert math.isnan(res.steps[-1].xi_pre)  # the step never reached its impact


@pytest.mark.slow
def test_energy_along_the_path_matches_simulated_power_and_impact_loss():
    """Net actuator work over a cyclic step = kinetic energy lost at the impact; the work from the
    along-path evaluation equals the integral of q'ᵀ B Γ over the simulated step."""
    g = calibrated(0.5)
    e = cycle_energy(g.biped, g.path, g.map, g.map.xi_c)
    q_f, c_f = g.path.q(g.path.th3_f), g.path.dq_dth3(g.path.th3_f)
    I_f = g.biped.momentum_row(q_f) @ c_f
    imp = g.biped.impact(q_f, c_f * (-math.sqrt(2 * g.map.xi_c) / I_f))
    assert e["work_net"] == pytest.approx(imp.kinetic_before - imp.kinetic_after, rel=1e-4)
    sim = Simulator(g.biped, g.path, engine="reference", sample_rate=4000.0)
    res = sim.run(*start(g, g.map.xi_c), 1)
    tr = res.trajectory
    power = sum(tr[f"dq_{n}"] * tr[f"torque_{m}"] for n, m in
                (("l1", "knee1"), ("l2", "knee2"), ("th1", "hip1"), ("th2", "hip2")))
    assert np.trapezoid(power, tr["t"]) == pytest.approx(e["work_net"], rel=2e-3)
    assert np.trapezoid(np.abs(power), tr["t"]) == pytest.approx(e["work_abs"], rel=1e-3)
    assert tr["t"][-1] == pytest.approx(e["duration"], rel=1e-4)
