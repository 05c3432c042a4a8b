"""Disturbances of a walk, tested as physics: a push at the hip, a plant unlike the controller's
model, sensor offsets, saturated torques, and a drop's edge at a stated place.

Independent routes: the push's velocity jump against the impulse-momentum balance of the
constrained robot in seven coordinates (the impact map's own equations with the hip's impulse
as the only external one besides the stance foot's); the disturbed closed loop (the controller's
torques from its own model, the plant solved for q'') against the tracked loop (q'' from the zero
dynamics) where the two must be the same robot; the dig depth against the sampled trajectory of
the same run.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from arcstudy.model.params import GaitParams, RobotParams
from arcstudy.sim.hybrid import Simulator, cycle_start_state
from arcstudy.studies.terrain import point as terrain
from arcstudy.studies.common import prepare
from arcstudy.studies.terrain.options import TerrainOptions

#: One fixed ground of a few steps: a drop, a step up, level (a drop of 6 mm: from 9 mm the next
#: stance foot lifts off at once at R = 0.5, D330).
GROUND = [-0.006, 0.005, 0.0, -0.004]


@pytest.fixture(scope="module")
def gait():
    g = prepare(RobotParams(radius=0.5), GaitParams(), calibrate_xi=16.27)
    q0, dq0 = cycle_start_state(g.biped, g.path, g.map.xi_c)
    return g, q0, dq0


def _sim(g, **kwargs):
    return Simulator(g.biped, g.path, engine="fast", rtol=1e-8, atol=1e-8, sample_rate=0.0, **kwargs)


def _push_balance(biped, q0, dq0, impulse, trailing_contact):
    """The push's velocity jump in seven coordinates (q, x_H, y_H), independently of ``_push``'s five:
    De dqe = e_xH P + J1^T L1 (+ J2n^T lam), J1 dqe = 0 (the stance foot rolls) and, with the trailing
    foot's normal impulse, J2n (qe' + dqe) = 0 (it stops vertically). Returns (dqe, L1, lam)."""
    qe, dqe0 = biped.extended_state(q0, dq0)
    De = biped.mass_matrix_ext(qe)
    J1, J2 = biped.contact_jacobians_ext(qe)
    rows = np.vstack([J1, J2[1:]]) if trailing_contact else J1
    k = len(rows)
    kkt = np.block([[De, -rows.T], [rows, np.zeros((k, k))]])
    rhs = np.zeros(7 + k)
    rhs[5] = impulse
    if trailing_contact:
        rhs[-1] = -J2[1] @ dqe0
    solution = np.linalg.solve(kkt, rhs)
    return solution[:7], solution[7:9], (solution[9] if trailing_contact else 0.0)


@pytest.mark.parametrize("impulse", [0.7, -0.7])
def test_a_push_changes_the_velocities_as_the_impulse_momentum_balance_of_the_constrained_robot(gait, impulse):
    """A push forward drives the trailing foot, which touches the ground at the step's start, into the
    ground: the ground takes a normal impulse there (lam > 0) and the foot stops vertically. A push
    backward lifts it: no impulse there (the complementarity of a unilateral contact, both cases)."""
    g, q0, dq0 = gait
    biped = g.biped
    x = np.concatenate([q0, dq0])
    lam_five = _sim(g)._push(x, impulse)
    dq_jump = x[5:] - dq0
    free, _, _ = _push_balance(biped, q0, dq0, impulse, trailing_contact=False)
    qe, dqe0 = biped.extended_state(q0, dq0)
    foot_rises = biped.contact_jacobians_ext(qe)[1][1] @ (dqe0 + free) >= 0.0
    assert foot_rises == (impulse < 0)  # the case each sign is meant to test
    dqe, ground_impulse, lam = _push_balance(biped, q0, dq0, impulse, trailing_contact=not foot_rises)
    assert lam > 0.0 or foot_rises  # the ground pushes, never pulls
    assert lam_five == pytest.approx(lam, rel=1e-8, abs=1e-14)
    np.testing.assert_allclose(dq_jump, dqe[:5], rtol=1e-9, atol=1e-12)
    # the hip's own velocity jump, through the hip's Jacobian of the five coordinates
    hip_jacobian = np.array(biped.gen.hip_jacobian(q0, biped.p)).reshape(2, 5)
    np.testing.assert_allclose(hip_jacobian @ dq_jump, dqe[5:], rtol=1e-9, atol=1e-12)
    # the whole robot's momentum takes the push plus the ground's impulses (the stance foot's, and
    # the trailing foot's, vertical)
    momentum = biped.total_mass * biped.com_jacobian(q0) @ dq_jump
    np.testing.assert_allclose(momentum, [impulse + ground_impulse[0], ground_impulse[1] + lam], rtol=1e-9,
                               atol=1e-10)
    # the stance foot's impulse acts at its contact point: the angular momentum about it takes the
    # push's moment, (r_H - r_c) x (P, 0), and the trailing foot's, (x_t - x_c) lam (counter-clockwise positive)
    hip, contact, trailing = biped.hip(q0), biped.contact_point(q0), biped.swing_foot(q0)
    jump = biped.momentum_row(q0) @ dq_jump
    assert jump == pytest.approx(-(hip[1] - contact[1]) * impulse + (trailing[0] - contact[0]) * lam, rel=1e-9)
    # the stance foot's contact point does not move, and the trailing foot does not move into the ground
    extended = np.concatenate([dq0 + dq_jump, hip_jacobian @ (dq0 + dq_jump)])
    J1, J2 = biped.contact_jacobians_ext(qe)
    np.testing.assert_allclose(J1 @ np.concatenate([dq_jump, hip_jacobian @ dq_jump]), 0.0, atol=1e-12)
    assert J2[1] @ extended >= -1e-12
    if not foot_rises:
        assert J2[1] @ extended == pytest.approx(0.0, abs=1e-12)


def test_the_compiled_push_is_the_python_push_and_a_forward_push_speeds_the_walk(gait):
    g, q0, dq0 = gait
    pushes = [0.0, 0.4, -0.3]
    compiled = _sim(g).run(q0, dq0, 4, record=False, ground=GROUND, push=pushes)
    python = _sim(g).reference_run(q0, dq0, 4, record=False, ground=GROUND, push=pushes)
    nominal = _sim(g).run(q0, dq0, 4, record=False, ground=GROUND)
    assert compiled.status == python.status == nominal.status == "ok"
    for a, b in zip(compiled.steps, python.steps):
        assert a.xi_start == pytest.approx(b.xi_start, rel=1e-10)
        assert a.xi_pre == pytest.approx(b.xi_pre, rel=1e-7)
    assert compiled.steps[0].xi_pre == nominal.steps[0].xi_pre  # no push in step 0: the same step, bitwise
    # the robot walks towards +x: a push forward adds to the momentum about the contact, one backward takes
    assert compiled.steps[1].xi_start > nominal.steps[1].xi_start
    after = _sim(g).run(q0, dq0, 3, record=False, ground=GROUND, push=[0.0, 0.4, 0.0])
    assert compiled.steps[2].xi_start < after.steps[2].xi_start


def test_a_plant_and_sensors_equal_to_the_controllers_model_reproduce_the_nominal_walk(gait):
    g, q0, dq0 = gait
    nominal = _sim(g).run(q0, dq0, 4, record=False, ground=GROUND)
    # the controller's torques from its model at the measured state, then D q'' = B Gamma - H solved for
    # the plant: another route to the same q'' as the zero dynamics (to round-off, not bitwise)
    same_plant = _sim(g).run(q0, dq0, 4, record=False, ground=GROUND, plant=g.robot)
    zero_noise = _sim(g).run(q0, dq0, 4, record=False, ground=GROUND, noise=np.zeros((4, 6)))
    for run in (same_plant, zero_noise):
        assert run.status == "ok"
        for a, b in zip(run.steps, nominal.steps):
            assert a.xi_pre == pytest.approx(b.xi_pre, rel=1e-9)
            assert a.duration == pytest.approx(b.duration, abs=1e-9)
    heavy = g.robot.replace(torso_mass=1.2 * g.robot.torso_mass, torso_inertia=1.2 * g.robot.torso_inertia)
    other = _sim(g).run(q0, dq0, 4, record=False, ground=GROUND, plant=heavy)
    assert abs(other.steps[-1].xi_pre - nominal.steps[-1].xi_pre) > 1e-3 * nominal.steps[-1].xi_pre
    offset = np.zeros((4, 6))
    offset[:, 0] = 0.01  # the controller reads th3 10 mrad off: it tracks the path at the wrong phase
    biased = _sim(g).run(q0, dq0, 4, record=False, ground=GROUND, noise=offset)
    assert abs(biased.steps[0].duration - nominal.steps[0].duration) > 1e-4


def test_a_torque_limit_above_every_torque_changes_nothing_and_one_below_holds_every_torque(gait):
    g, q0, dq0 = gait
    nominal = Simulator(g.biped, g.path, engine="fast", rtol=1e-8, atol=1e-8, sample_rate=200.0).run(
        q0, dq0, 3, record=True, ground=GROUND)
    torques = np.column_stack([nominal.trajectory[f"torque_{n}"] for n in ("knee1", "knee2", "hip1", "hip2")])
    loose = Simulator(g.biped, g.path, engine="fast", rtol=1e-8, atol=1e-8, sample_rate=200.0,
                      torque_limit=(1e6,) * 4).run(q0, dq0, 3, record=True, ground=GROUND)
    for a, b in zip(loose.steps, nominal.steps):
        assert (a.xi_pre, a.duration, a.tracking_error) == (b.xi_pre, b.duration, b.tracking_error)
    np.testing.assert_array_equal(loose.trajectory["q_th3"], nominal.trajectory["q_th3"])
    hip_limit = 0.6 * np.abs(torques[:, 2:]).max()
    limits = (1e6, 1e6, hip_limit, hip_limit)
    tight = Simulator(g.biped, g.path, engine="fast", rtol=1e-8, atol=1e-8, sample_rate=200.0,
                      torque_limit=limits).run(q0, dq0, 3, record=True, ground=GROUND)
    applied = np.column_stack([tight.trajectory[f"torque_{n}"] for n in ("knee1", "knee2", "hip1", "hip2")])
    assert np.abs(applied[:, 2:]).max() <= hip_limit * (1 + 1e-12)
    assert np.isclose(np.abs(applied[:, 2:]).max(), hip_limit)  # the limit binds
    # the saturated hips (at the end of each step, where the hip torques peak) change the walk
    assert abs(tight.steps[-1].xi_pre - nominal.steps[-1].xi_pre) > 1e-4


def test_a_drop_edge_behind_the_stance_foot_is_off_edge_and_one_ahead_of_the_trailing_foot_digs(gait):
    g, q0, dq0 = gait
    level = _sim(g).run(q0, dq0, 3, record=False)
    for edge in ("trailing_contact", 0.05, 0.3):
        # no drop, no edge: level walking is the same walk, bitwise
        other = _sim(g, edge=edge).run(q0, dq0, 3, record=False)
        assert [s.xi_pre for s in other.steps] == [s.xi_pre for s in level.steps]
    foothold = -g.robot.radius * q0[4]
    contact = -g.robot.radius * level.steps[0].th3_pre  # where the stance foot is at the impact
    behind = _sim(g, edge=0.5 * (contact - foothold)).run(q0, dq0, 3, record=False, ground=[-0.006])
    assert behind.status == "off_edge" and behind.steps[0].status == "off_edge", behind.reason
    # 1 cm beyond the trailing foot's contact: the foot leaving the upper tread goes into it
    ahead = contact - foothold + 0.01
    dig = _sim(g, edge=ahead).run(q0, dq0, 3, record=False, ground=[-0.006])
    assert dig.status == "dig" and len(dig.steps) == 2, dig.reason
    depth = float(dig.reason.split(" m into")[0].split()[-1])
    # the same run sampled densely (an edge does not change the dynamics): the trailing foot's lowest
    # height above the upper tread (+1 cm in the new frame) while behind the edge
    run = Simulator(g.biped, g.path, engine="fast", rtol=1e-8, atol=1e-8, sample_rate=4000.0).run(
        q0, dq0, 2, record=True, ground=[-0.006])
    traj = run.trajectory
    second = traj["step"] == 1
    q = np.column_stack([traj[f"q_{n}"] for n in ("l1", "l2", "th1", "th2", "th3")])[second]
    feet = np.array([g.biped.swing_foot(qi) for qi in q])
    edge_in_new_frame = foothold + ahead + run.steps[0].x_origin - run.steps[1].x_origin
    over = feet[:, 1] - 0.01
    inside = (feet[:, 0] < edge_in_new_frame) & (np.arange(len(q)) > 0) & (np.arange(len(q)) < len(q) - 1)
    assert inside.any()
    # the dig is measured on the statistics' instants (200 Hz, as a scuff): at most as deep as the dense
    # scan's, which confirms the foot below the tread
    dense_depth = -over[inside].min()
    assert 1e-4 < depth <= dense_depth * (1 + 1e-9) < 1e-2


@pytest.mark.slow
def test_the_mfpt_falls_with_the_push_in_the_chain_and_the_monte_carlo():
    """R = 0.5, sigma = 4 mm, push_std 0, 0.45, 0.9 N s: the MFPT falls with the push, by the chain
    and by 400 walks. (A strict xfail from D332 to D442: with 30 walks the Monte Carlo read 71.3,
    88.5, 28.0 (intervals -30 % to +55 %), which the reason took for the chain; the chain was monotone
    throughout. 400 walks: 88.9, 79.1, 36.9; the chain 85.2, 66.4, 31.9 after D440. After D480 and
    D482: 88.8, 78.9, 36.7; the chain 85.2, 75.0, 33.8.)"""
    options = TerrainOptions(height_std=0.004, push_std=(0.0, 0.45, 0.9), runs=400, max_steps=300, mesh_xi=7,
                             mesh_heights=5, push_nodes=3, cache_mesh=False, calibrate_xi=16.27)
    rows = terrain.run_point(RobotParams(radius=0.5), GaitParams(), options)["terrain"]
    assert [r["push_std"] for r in rows] == [0.0, 0.45, 0.9]
    chain = [r["mfpt_markov"] for r in rows]
    mc = [r["mfpt_mc"] for r in rows]
    assert all(a > b for a, b in zip(chain, chain[1:])), chain
    assert all(a >= b for a, b in zip(mc, mc[1:])) and mc[0] > mc[-1], mc
    for r in rows:  # where the walks fall, the chain lies within the Monte Carlo interval widened by a quarter
        if r["falls"] >= 10:
            assert r["mfpt_mc_low"] / 1.25 <= r["mfpt_markov"] <= r["mfpt_mc_high"] * 1.25, r


def test_after_a_forward_push_the_trailing_foot_stays_above_the_ground_it_leaves():
    """R = L = 0.8, level ground, the cycle's state pushed forward by 1.5 N s: without the trailing
    foot's normal impulse the push drove that foot about 20 um into the ground for 6 ms, which the
    loop's 5 ms check instants caught only within ~0.3 mm of level ground (D480). Checked on a dense
    grid of the step's first 30 ms (not the loop's instants), from the state the push leaves."""
    g = prepare(RobotParams(radius=0.8), GaitParams(), calibrate_xi=16.27)
    q0, dq0 = cycle_start_state(g.biped, g.path, g.map.xi_c)
    sim = _sim(g)
    x = np.concatenate([q0, dq0])
    lam = sim._push(x, 1.5)
    _, _, _, pieces = sim.step(x, 0.0)
    heights = []
    for t in np.linspace(0.0, 0.03, 601)[1:]:
        piece = next(pc for pc in pieces if t <= pc.t[-1])
        heights.append(g.biped.swing_foot(np.asarray(piece.sol(t))[:5])[1])
    assert min(heights) > -1e-9
    assert lam > 0.0  # the ground took an impulse at the trailing foot
    assert sim.run(q0, dq0, 2, record=False, push=[1.5, 0.0]).status == "ok"


@pytest.mark.slow
def test_the_chain_follows_the_monte_carlo_under_pushes_at_a_foot_radius_of_the_leg_length():
    """R = 0.8, sigma = 4 mm, push_std 0.6 and 0.9 N s (rough-ground-disturbances' rows): the chain
    lies inside the 95 % interval of 400 walks. Before D480 it was 13.8 and 5.7 against 33.1
    [30.1, 36.6] and 25.7 [23.3, 28.3]: the mesh's level node h = 0 scuffed after every forward push
    beyond ~1.2 N s (the trailing foot driven into the ground it leaves), a fate of a 0.3 mm window of
    heights that the walks land in about 3 % of the time, and the chain's hat functions gave it to
    nearly every step. Between D480 and D482, 0.9 N s was 39.9 against 33.3 [30.3, 36.8]: the push
    meshes stopped at 0.4 xi_c, above the basin's edge where a quarter of the pushed walks rock back."""
    options = TerrainOptions(height_std=0.004, push_std=(0.6, 0.9), push_nodes=3, runs=400, max_steps=150,
                             seed=2022, mesh_xi=9, mesh_heights=5, cache_mesh=False, calibrate_xi=16.27)
    rows = terrain.run_point(RobotParams(radius=0.8), GaitParams(), options)["terrain"]
    assert [r["push_std"] for r in rows] == [0.6, 0.9]
    for row in rows:
        assert row["mfpt_mc_low"] <= row["mfpt_markov"] <= row["mfpt_mc_high"], row
        assert row["falls"] >= 300 and row["falls_scuff"] == 0


def test_a_disturbance_the_chain_cannot_hold_says_so_in_its_row():
    options = TerrainOptions(height_std=0.004, mass_std=0.05, sensor_std=0.002, runs=4, max_steps=20, mesh_xi=5,
                             mesh_heights=3, cache_mesh=False, calibrate_xi=16.27)
    out = terrain.run_point(RobotParams(radius=0.5), GaitParams(), options)
    row = out["terrain"][0]
    assert math.isnan(row["mfpt_markov"])
    assert "mass_std" in row["markov_note"] and "sensor_std" in row["markov_note"]
    assert len(out["terrain_runs"]["scuff_depth"]) == 4


@pytest.mark.xfail(strict=True, reason=(
    "D332: the walk of D227 now lifts off at the start of an earlier step (D330), so the step with "
    "the event 3.6e-8 s after a node is not reached; no other case was searched for"))
def test_an_event_just_after_an_accepted_step_leaves_the_step_statistics_physical():
    """The walk of rough-ground-terrain (R = 0.2, sigma = 10 mm, run 3) whose step 11 ended as a
    scuff 1.87 m deep: its guard event came 3.6e-8 s after an accepted step's end (3e-6 of a step),
    and the degree-11 Hermite through the two nodes swung by metres between them (D112, D227). Now
    the fast engine's statistics of that step match the reference engine's (scipy's dense output)."""
    from arcstudy.sim.ground import FLAT, ground_levels
    from arcstudy.studies.step_height.point import prepare_cycle

    options = TerrainOptions(height_std=(0.0, 0.008, 0.010, 0.012), runs=50, max_steps=200, seed=2009)
    g, sim = prepare_cycle(RobotParams(radius=0.2), GaitParams(), options)
    q0, dq0 = cycle_start_state(g.biped, g.path, g.map.xi_c)
    heights = terrain.draw_heights(terrain.run_stream(options.seed, terrain.point_key(g.robot, g.gait), 2, 3),
                                   0.010, "normal", 12)
    before = sim.run(q0, dq0, 11, record=False, ground=list(heights))
    assert before.status == "ok"
    x = np.concatenate(before.final_state)
    levels = FLAT
    for k in range(12):
        levels = ground_levels(list(heights), k, levels)
    stats = {}
    for engine in ("fast", "reference"):
        s = Simulator(g.biped, g.path, gains=sim.gains, engine=engine, rtol=1e-8, atol=1e-8, sample_rate=0.0)
        outcome, _, _, pieces = s.step(x, 0.0, levels)
        assert outcome == "touchdown"
        stats[engine] = s._statistics(pieces, 11, 0.0, False, levels)[0]
    tracking, min_ry, _, clearance, _ = stats["fast"]
    assert clearance == pytest.approx(stats["reference"][3], abs=1e-6) and clearance > -1e-6
    assert tracking == pytest.approx(stats["reference"][0], abs=1e-6) and tracking < 0.1
    assert min_ry == pytest.approx(stats["reference"][1], rel=1e-4) and min_ry > 0
