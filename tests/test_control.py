"""Step-to-step control (issue 21): the re-timed path and event feedback, checked as physics.

- the re-timed path meets its conditions (starts on the measured outputs and slopes, ends on the
  designed final conditions) and, from the designed start, is the designed path;
- on flat ground a re-timed run is the fixed run bitwise (the acceptance test of part 1);
- deadbeat feedback at R = 0.5 brings a 20 % perturbation of xi back within 1e-3 of xi_c in at most
  two steps of the *full* simulation, with a closed-loop multiplier below 0.05 on the map and in
  the simulation (part 2);
- the linear law's simulated multiplier is (1 - gain) delta2, the map's linearisation (an
  independent route: finite differences of the full simulation against the analytic map);
- a config without ``control:`` hashes and resolves as before; with one it is validated, hashed
  and recorded.
"""

from __future__ import annotations

import numpy as np
import pytest

from arcstudy.control.retiming import post_impact_outputs, retimed_path, step_end
from arcstudy.analysis.stepping import DEADBEAT_TOLERANCE, StepController
from arcstudy.model.params import GaitParams, RobotParams
from arcstudy.sim.hybrid import Simulator, cycle_start_state
from arcstudy.studies.common import prepare
from arcstudy.studies.control import closed_loop_multipliers, simulated_multiplier, step_controller
from arcstudy.sweep.config import ConfigError, config_hash, expand, parse_config, resolved_config
from arcstudy.studies.options import ControlOptions, EventOptions


@pytest.fixture(scope="module")
def gait05():
    return prepare(RobotParams(radius=0.5), GaitParams(), calibrate_xi=16.27)


def test_retimed_path_meets_its_conditions(gait05):
    g = gait05
    end = step_end(g.path)
    th3, h, s = 0.19, g.path.h(0.12) + np.array([0.05, -0.02, 0.01, -0.015]), np.array([-1.2, 0.3, 0.2, -0.4])
    path = retimed_path(end, th3, h, s)
    assert np.allclose(path.h(th3), h, atol=1e-12) and np.allclose(path.h(th3, 1), s, atol=1e-11)
    assert np.allclose(path.h(g.path.th3_f), g.path.h(g.path.th3_f), atol=1e-12)
    assert np.allclose(path.h(g.path.th3_f, 1), g.path.h(g.path.th3_f, 1), atol=1e-11)
    # the middle condition sits at the designed phase of th3 = 0: s_m = th3_i / (th3_i - th3_f)
    s_m = g.path.th3_i / (g.path.th3_i - g.path.th3_f)
    assert np.allclose(path.h(th3 - s_m * (th3 - g.path.th3_f)), g.path.h(0.0), atol=1e-12)
    # from the designed start it is the designed path
    c = g.path.conditions
    same = retimed_path(end, g.path.th3_i, c["h_i"], c["s_i"])
    assert np.allclose(same.coeffs, g.path.coeffs, rtol=1e-9, atol=1e-9)


def test_retimed_path_with_extra_terms_keeps_them_on_the_designed_step():
    g = prepare(RobotParams(radius=0.3), GaitParams(extra_coefficients=((0.02, -0.01), (0.0, 0.01),
                                                                         (0.003, 0.0), (-0.002, 0.001))),
                calibrate_xi=16.27)
    c = g.path.conditions
    same = retimed_path(step_end(g.path, g.gait.extra_coefficients), g.path.th3_i, c["h_i"], c["s_i"])
    assert same.coeffs.shape == g.path.coeffs.shape
    assert np.allclose(same.coeffs, g.path.coeffs, rtol=1e-9, atol=1e-9)


def test_renormalised_equals_fixed_bitwise_on_flat_ground(gait05):
    g = gait05
    q0, dq0 = cycle_start_state(g.biped, g.path, 1.2 * g.map.xi_c)  # on the path, off the cycle
    fixed = Simulator(g.biped, g.path, engine="fast", sample_rate=100.0).run(q0, dq0, 6)
    controller = StepController(g.biped, g.gait, g.path)
    retimed = Simulator(g.biped, g.path, engine="fast", sample_rate=100.0, step_control=controller).run(q0, dq0, 6)
    assert fixed.status == retimed.status == "ok"
    assert [s.xi_pre for s in fixed.steps] == [s.xi_pre for s in retimed.steps]
    assert all(np.array_equal(fixed.trajectory[k], retimed.trajectory[k]) for k in fixed.trajectory)
    assert not any(entry["retimed"] for entry in retimed.control)


def test_after_a_step_down_the_retimed_step_starts_on_its_path(gait05):
    """The fixed path starts the step after a drop with an output error; the re-timed one without."""
    g = gait05
    q0, dq0 = cycle_start_state(g.biped, g.path, g.map.xi_c)
    controller = StepController(g.biped, g.gait, g.path)
    sim = Simulator(g.biped, g.path, engine="fast", sample_rate=0.0, step_control=controller)
    run = sim.run(q0, dq0, 2, record=False, ground=[-0.02])
    assert run.status == "ok" and run.control[1]["retimed"]
    q, dq = cycle_start_state(g.biped, g.path, g.map.xi_c)
    first = Simulator(g.biped, g.path, engine="fast", sample_rate=0.0).run(q, dq, 1, record=False, ground=[-0.02])
    q_plus, dq_plus = first.final_state
    th3, h, s = post_impact_outputs(q_plus, dq_plus)
    assert th3 > g.path.th3_i + 0.02  # the drop spreads the legs: the next step starts behind th3_i
    assert np.max(np.abs(h - g.path.h(th3))) > 1e-2  # the fixed path's error there
    sim.use_path(controller.after_impact(q_plus, dq_plus))
    tracked = sim.controller.path
    assert np.max(np.abs(h - tracked.h(th3))) < 1e-12
    assert np.max(np.abs(s - tracked.h(th3, 1))) < 1e-10
    errors, rates = sim.controller.errors(q_plus, dq_plus)
    assert np.max(np.abs(errors)) < 1e-12 and np.max(np.abs(rates)) < 1e-9


def _deadbeat(g, parameter="torso_mid", **law):
    control = ControlOptions(phase="renormalised", event=EventOptions(parameter=parameter, **law))
    return step_controller(g, control)


def test_deadbeat_feedback_recovers_in_two_steps(gait05):
    """Acceptance: R = 0.5, flat ground, 20 % perturbation of xi: the full simulation's pre-impact xi
    within 1e-3 of xi_c after at most 2 steps; closed-loop multiplier below 0.05 (map and simulation)."""
    g = gait05
    controller = _deadbeat(g)
    sim = Simulator(g.biped, g.path, engine="fast", sample_rate=0.0, step_control=controller)
    for scale in (1.2, 0.8):
        q0, dq0 = cycle_start_state(g.biped, g.path, scale * g.map.xi_c)
        run = sim.run(q0, dq0, 4, record=False)
        assert run.status == "ok"
        errors = [abs(s.xi_pre - g.map.xi_c) / g.map.xi_c for s in run.steps]
        assert errors[1] < 1e-3 and max(errors[1:]) < 1e-3, errors
        # the open loop is still 20 % x delta2 away after one step
        open_loop = Simulator(g.biped, g.path, engine="fast", sample_rate=0.0).run(q0, dq0, 2, record=False)
        assert abs(open_loop.steps[1].xi_pre - g.map.xi_c) / g.map.xi_c > 0.1
    m = closed_loop_multipliers(controller, g.map.xi_c)
    assert abs(m["closed_loop_map"]) < 0.05 and abs(m["closed_loop_parameter"]) < 0.05
    assert abs(simulated_multiplier(sim, controller, g.path, g.map.xi_c)) < 0.05
    lo, hi = controller.law.bounds
    assert lo < controller.nominal_value < hi


@pytest.mark.parametrize("gain", [0.5, 1.0])
def test_linear_law_multiplier_is_one_minus_gain_times_delta2(gait05, gain):
    g = gait05
    controller = _deadbeat(g, law="linear", gain=gain)
    sim = Simulator(g.biped, g.path, engine="fast", sample_rate=0.0, step_control=controller)
    simulated = simulated_multiplier(sim, controller, g.path, g.map.xi_c, eps=1e-4)
    expected = (1.0 - gain) * g.map.delta2
    assert simulated == pytest.approx(expected, abs=5e-3)
    assert closed_loop_multipliers(controller, g.map.xi_c)["closed_loop_map"] == pytest.approx(expected, abs=1e-3)


def test_a_final_parameter_leaves_a_parameter_mode(gait05):
    """Feedback on the torso angle at impact moves the impact that starts the next step: xi is still
    deadbeat, but the parameter has a mode of its own, which the map reports and the simulation shows."""
    g = gait05
    # without limits: the torso angle at impact is at its feasible range's end on this cycle
    controller = _deadbeat(g, "torso_angle", friction=None, min_normal_force=0.0, clearance=0.0)
    m = closed_loop_multipliers(controller, g.map.xi_c)
    assert abs(m["closed_loop_map"]) < 0.05
    assert 0.1 < abs(m["closed_loop_parameter"]) < 1.0
    sim = Simulator(g.biped, g.path, engine="fast", sample_rate=0.0, step_control=controller)
    q0, dq0 = cycle_start_state(g.biped, g.path, 1.1 * g.map.xi_c)
    run = sim.run(q0, dq0, 6, record=False)
    p = np.array([entry["parameter"] for entry in run.control]) - controller.nominal_value
    ratios = p[2:] / p[1:-1]
    assert np.allclose(ratios, m["closed_loop_parameter"], atol=0.1), (ratios, m)


CONFIG = {"study": "simulation", "robot": {"radius": 0.5}, "simulation": {"steps": 3}}


def test_control_section_is_validated_hashed_and_recorded():
    plain = parse_config(CONFIG)
    assert "control" not in resolved_config(plain)
    fixed = parse_config({**CONFIG, "control": {"phase": "fixed"}})
    controlled = parse_config({**CONFIG, "control": {"phase": "renormalised", "event": {"parameter": "torso_mid"}}})
    assert resolved_config(controlled)["control"]["event"]["parameter"] == "torso_mid"
    assert len({config_hash(plain), config_hash(fixed), config_hash(controlled)}) == 3
    again = parse_config(resolved_config(controlled))
    assert config_hash(again) == config_hash(controlled) and again.options.control == controlled.options.control
    with pytest.raises(ConfigError, match="control.event.law"):
        parse_config({**CONFIG, "control": {"phase": "renormalised", "event": {"law": "pid"}}}, file="c.yaml")
    with pytest.raises(ConfigError, match="needs phase: renormalised"):
        parse_config({**CONFIG, "control": {"event": {}}})
    with pytest.raises(ConfigError, match="does not walk"):
        parse_config({"study": "energy", "control": {"phase": "renormalised"}})
    with pytest.raises(ConfigError, match="top-level"):
        parse_config({**CONFIG, "simulation": {"control": {}}})


def _tables(config):
    from arcstudy.sweep.config import expand

    point = expand(config)[0]
    return config.spec.run(point.robot, point.gait, config.options)


@pytest.mark.parametrize("study, section", [
    ("simulation", {"steps": 4, "xi_scale": 1.15, "sample_rate": 50.0}),
    ("terrain", {"runs": 2, "max_steps": 4, "height_std": 0.0, "markov": False, "gsn_steps": 3}),
])
def test_flat_ground_tables_are_those_without_control(study, section):
    """The paper configs' studies on flat ground: a re-timed path gives the table without control:
    value for value (the columns the control section adds aside)."""
    base = {"study": study, "robot": {"radius": 0.5}, study: section}
    plain = _tables(parse_config(base))
    retimed = _tables(parse_config({**base, "control": {"phase": "renormalised"}}))
    added = {"controller", "retimed", "parameter", "saturated", "xi_predicted", "information",
             "parameter_low", "parameter_high", "saturated_share", "cost_of_transport", "energy_measure",
             "work_total_power", "work_actuator_abs", "work_positive", "work_negative", "work_electrical",
             "cot_total_power", "cot_actuator_abs", "cot_positive_work", "cot_electrical",
             "gsn", "gsn_xi"}  # the GSN steps +-1 mm: not flat ground, so the re-timing acts there
    for name, table in plain.items():
        from arcstudy.declare import as_rows

        rows_a, rows_b = as_rows(table), as_rows(retimed[name])
        assert len(rows_a) == len(rows_b) > 0
        for a, b in zip(rows_a, rows_b):
            differ = [k for k in set(a) - added if not _same(a[k], b[k])]
            assert not differ, (name, differ)


def _same(a, b) -> bool:
    """Equal, NaN equal to NaN (bitwise for floats)."""
    if isinstance(a, float) and isinstance(b, float):
        return a == b or (a != a and b != b)
    return a == b


def test_feedback_lowers_the_basin_edge_and_the_simulation_agrees(gait05):
    """The basin under deadbeat feedback: its lower edge (the map of the feedback-chosen path) is
    below the open loop's, and the full simulation completes the step just inside it and rocks back
    just outside."""
    from arcstudy.studies.control import closed_loop_lower_edge

    g = gait05
    controller = _deadbeat(g)
    edge = closed_loop_lower_edge(controller, g.map)
    assert edge < 0.95 * g.map.xi_min
    sim = Simulator(g.biped, g.path, engine="fast", sample_rate=0.0, max_step_time=60.0, step_control=controller)
    for factor, expected in ((1.03, "ok"), (0.97, "rocked_back")):
        q0, dq0 = cycle_start_state(g.biped, g.path, factor * edge)
        assert sim.run(q0, dq0, 1, record=False).status == expected


def test_the_basin_s_upper_edge_under_feedback_and_the_simulation_agrees(gait05):
    """The upper edge of the controlled loop (the ground reaction along each feedback-chosen path):
    the full simulation keeps contact just inside it and lifts off just outside; without an event
    law the same search gives the open loop's closed-form edges (an independent route: bisection of
    the reaction along the re-timed path against the affine bound of analysis.cycle.upper_edge)."""
    from arcstudy.analysis.cycle import path_profile, upper_edge
    from arcstudy.studies.control import closed_loop_basin, closed_loop_upper_edge

    g = gait05
    xi_max, why = upper_edge(g.biped, g.map, path_profile(g.biped, g.path, g.map), friction=g.gait.friction)
    plain = StepController(g.biped, g.gait, g.path)
    low, high, reason = closed_loop_basin(plain, g)
    assert reason == why == "lift_off"
    assert high == pytest.approx(xi_max, rel=2e-4) and low == pytest.approx(g.map.xi_min, rel=2e-3)
    controller = _deadbeat(g)
    edge, reason = closed_loop_upper_edge(controller, g.map, xi_max, g.gait.friction)
    assert reason == "lift_off" and abs(edge / xi_max - 1) > 1e-2  # the feedback moves it
    sim = Simulator(g.biped, g.path, engine="fast", sample_rate=0.0, step_control=controller)
    for factor, expected in ((0.98, "ok"), (1.02, "lift_off")):
        q0, dq0 = cycle_start_state(g.biped, g.path, factor * edge)
        assert sim.run(q0, dq0, 1, record=False).status == expected, factor


def test_the_stability_study_reports_the_closed_loop(gait05):
    """The stability table with control.event: the multipliers on the map and in the full simulation,
    the closed loop's basin, and the law's values over it within the feasible range."""
    from arcstudy.declare import as_rows

    config = parse_config({"study": "stability", "robot": {"radius": 0.5},
                           "gait": {"torso_angle": float(gait05.gait.torso_angle)},
                           "control": {"phase": "renormalised", "event": {"parameter": "torso_mid"}}})
    point = expand(config)[0]
    row = as_rows(config.spec.run(point.robot, point.gait, config.options)["stability"])[0]
    assert row["controller"] == "event"
    assert abs(row["closed_loop_map"]) < 0.05 and abs(row["closed_loop_sim"]) < 0.05
    assert row["closed_loop_parameter"] == 0.0 and row["closed_loop_sim_parameter"] == 0.0  # a middle parameter
    assert row["xi_min_closed"] < row["xi_min"] < row["xi_c"] < row["xi_max_closed"]
    assert row["feasible_low"] <= row["parameter_low"] < row["parameter_high"] <= row["feasible_high"]


def test_a_list_of_controllers_is_the_terrain_study_s_only():
    terrain = {"study": "terrain", "terrain": {"runs": 2}}
    config = parse_config({**terrain, "control": [{"phase": "fixed"}, {"phase": "renormalised"}]})
    assert [c.phase for c in config.options.control] == ["fixed", "renormalised"]
    assert [c["phase"] for c in resolved_config(config)["control"]] == ["fixed", "renormalised"]
    with pytest.raises(ConfigError, match=r"control\[1\]\.phase"):
        parse_config({**terrain, "control": [{"phase": "fixed"}, {"phase": "retimed"}]})
    with pytest.raises(ConfigError, match="terrain study"):
        parse_config({**CONFIG, "control": [{"phase": "fixed"}]})
    with pytest.raises(ConfigError, match="library"):
        parse_config({**CONFIG, "control": {"phase": "renormalised", "library": [{"step_angle": 0.2}]}})
    with pytest.raises(ConfigError, match=r"control\.library\[0\]"):
        parse_config({**terrain, "control": {"phase": "renormalised", "library": [{"step_angel": 0.2}]}})


def test_walk_work_is_the_energy_study_s_on_the_cycle(gait05):
    """Every energy measure the terrain study measures along a walk, on level ground from the cycle,
    against the energy study's integral along the path (an independent route: the simulated
    trajectory at 200 Hz against the analytic cycle on 4001 points)."""
    from arcstudy.analysis.energy import cost_columns
    from arcstudy.analysis.limits import stance_limits
    from arcstudy.studies.control import ControlTally, walk_work
    from arcstudy.studies.terrain.options import TerrainOptions

    g = gait05
    actuators = TerrainOptions().actuator_model()
    q0, dq0 = cycle_start_state(g.biped, g.path, g.map.xi_c)
    sim = Simulator(g.biped, g.path, engine="fast", sample_rate=0.0)
    _, works, distance, steps = walk_work(sim, q0, dq0, np.zeros(4), actuators)
    cycle = stance_limits(g.biped, g.path, g.map, g.map.xi_c, points=4001)
    expected = cycle.works(actuators)
    assert steps == 3
    for name in ("work_total_power", "work_actuator_abs", "work_positive", "work_negative", "work_electrical"):
        assert works[name] / steps == pytest.approx(expected[name], rel=0.02), name
    assert works["work_total_power"] / steps == pytest.approx(cycle.work_abs, rel=0.02)
    assert distance / steps == pytest.approx(cycle.step_length, rel=1e-6)
    # the table's columns: per step, and each cost of transport over M g times the distance walked
    tally = ControlTally(cycle.weight, actuators)
    tally.add_work(works, distance, steps)
    columns = tally.energy_columns()
    analytic = cost_columns(expected, cycle.weight, cycle.step_length, "positive_work")
    for name in ("cot_total_power", "cot_actuator_abs", "cot_positive_work", "cot_electrical"):
        assert columns[name] == pytest.approx(analytic[name], rel=0.02), name
    assert columns["cost_of_transport"] == columns["cot_positive_work"]
    assert columns["energy_measure"] == "positive_work"


# --- several parameters: the minimum-norm deadbeat update (D251) ---------------------------------------

def test_deadbeat_on_two_parameters_recovers_in_two_steps(gait05):
    """The acceptance of part 2 with two parameters (the middle torso angle and the torso's final
    slope): back within 1e-3 of xi_c after at most 2 steps of the full simulation from +-20 %, the
    closed loop's multipliers below 0.05 on the map and in the simulation."""
    g = gait05
    controller = _deadbeat(g, ("torso_mid", "final_slope_torso"))
    assert controller.many and len(controller.law.bounds) == 2
    sim = Simulator(g.biped, g.path, engine="fast", sample_rate=0.0, step_control=controller)
    for scale in (1.2, 0.8):
        q0, dq0 = cycle_start_state(g.biped, g.path, scale * g.map.xi_c)
        run = sim.run(q0, dq0, 4, record=False)
        assert run.status == "ok"
        errors = [abs(s.xi_pre - g.map.xi_c) / g.map.xi_c for s in run.steps]
        assert max(errors[1:]) < 1e-3, errors
        assert all(len(entry["parameters"]) == 2 for entry in run.control)
        assert [entry["parameter"] for entry in run.control] == [entry["parameters"][0] for entry in run.control]
    m = closed_loop_multipliers(controller, g.map.xi_c)
    assert abs(m["closed_loop_map"]) < 0.05 and abs(m["closed_loop_parameter"]) < 0.05
    assert abs(simulated_multiplier(sim, controller, g.path, g.map.xi_c)) < 0.05


@pytest.mark.parametrize("scale", [1.003, 0.997])
def test_two_parameters_take_the_minimum_norm_change(gait05, scale):
    """One equation (xi_pred = xi_c) in two unknowns: the change, in each parameter's half-width w_k,
    is the minimum-norm one. Independent route: each parameter alone solves the same equation by its
    own secant iteration (changes n_1, n_2 in the same units); to first order the minimum-norm
    solution has 1 / |d|^2 = 1 / n_1^2 + 1 / n_2^2 and points along the normalised gradient."""
    g = gait05
    p0 = float(g.path.conditions["h_m"][1])
    bounds = ((p0 - 0.03, p0 + 0.03), (-1.0, 1.0))  # no limit binds: none of the three saturates
    limits = {"span": 2.0, "friction": None, "min_normal_force": 0.0, "clearance": 0.0}
    both = _deadbeat(g, ("torso_mid", "final_slope_torso"), bounds=bounds, **limits)
    alone = [_deadbeat(g, name, bounds=b, **limits) for name, b in zip(("torso_mid", "final_slope_torso"), bounds)]
    q, dq = cycle_start_state(g.biped, g.path, scale * g.map.xi_c)
    tol = DEADBEAT_TOLERANCE * g.map.xi_c
    chosen, saturated, residual = both.choose(q, dq, 0.0)
    assert not saturated and abs(residual) <= tol
    width = np.array([0.5 * (hi - lo) for lo, hi in both.law.bounds])
    d = (np.array(chosen) - np.array(both.nominal_value)) / width
    n = []
    for k, single in enumerate(alone):
        value, sat, r = single.choose(q, dq, 0.0)
        assert not sat and abs(r) <= tol
        n.append(abs(value - single.nominal_value) / width[k])
    assert np.linalg.norm(d) < min(n)  # smaller than either parameter alone
    assert 1.0 / np.linalg.norm(d) ** 2 == pytest.approx(sum(1.0 / v ** 2 for v in n), rel=5e-3)
    # parallel to the gradient in normalised units (d_1 / d_2 = n_2 / n_1 for a linear residual; to
    # first order only: the final slope alone moves 0.6 of its half-width, where the residual bends by ~1 %)
    assert d[0] / d[1] == pytest.approx(n[1] / n[0], rel=3e-2)


def test_several_parameters_are_validated():
    base = {**CONFIG, "control": {"phase": "renormalised"}}
    ok = parse_config({**base, "control": {"phase": "renormalised",
                                           "event": {"parameter": ["torso_mid", "step_angle"],
                                                     "bounds": [[-0.1, 0.1], [0.1, 0.3]]}}})
    assert ok.options.control.event.names == ("torso_mid", "step_angle")
    for event, words in (({"parameter": ["torso_mid", "torso_mid"]}, "each parameter once"),
                         ({"parameter": ["torso_mid", "torso_mid_ratio"]}, "the same middle torso angle"),
                         ({"parameter": ["torso_mid", "step_angle"], "bounds": [-0.1, 0.1]}, "one [low, high] per"),
                         ({"parameter": "torso_mid", "bounds": [[-0.1, 0.1]]}, "for the one parameter"),
                         ({"parameter": ["torso_mid", "step_angel"]}, "control.event.parameter")):
        with pytest.raises(ConfigError, match="control.event") as err:
            parse_config({**base, "control": {"phase": "renormalised", "event": event}}, file="c.yaml")
        assert words in str(err.value), (event, str(err.value))


def test_the_basin_study_under_feedback_checks_both_of_its_edges():
    """The basin study with control.event reports the closed loop's two edges, and its full-simulation
    checks on both sides of both agree with them."""
    from arcstudy.declare import as_rows

    config = parse_config({"study": "basin", "robot": {"radius": 0.5}, "basin": {"grid": 6},
                           "control": {"phase": "renormalised", "event": {"parameter": "torso_mid"}}})
    point = expand(config)[0]
    tables = config.spec.run(point.robot, point.gait, config.options)
    basin = as_rows(tables["basin"])[0]
    assert basin["xi_min_closed"] < basin["xi_min"] and basin["xi_max_closed_reason"] == "lift_off"
    checks = as_rows(tables["basin_checks"])
    assert {(c["edge"], c["side"]) for c in checks} == {("lower", "inside"), ("lower", "outside"),
                                                        ("upper", "inside"), ("upper", "outside")}
    assert all(c["agrees"] for c in checks), checks
    fates = {r["fate"] for r in as_rows(tables["basin_grid"])}
    assert "converges" in fates and "lifts_off" in fates
