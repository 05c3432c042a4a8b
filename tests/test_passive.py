"""Physics of the passive compass-gait walker with arc feet (``model/passive.py``, ``analysis/passive.py``).

Every check is an invariant or an independent route: energy, angular momentum written out by hand
from the point masses, Goswami et al. (1998)'s closed-form impact, the fixed point's residual, the
Jacobian's independence of its difference step.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from arcstudy.analysis import passive as walk
from arcstudy.model.passive import PassiveParams, load_model

DEFAULT = PassiveParams()  # Goswami's compass gait on slope 0.01 rad


@pytest.fixture(scope="module")
def gaits():
    """The gaits at R = 0 and R = 0.5 l (continued from R = 0)."""
    return {r: walk.gait_at(DEFAULT.replace(radius=r)) for r in (0.0, 0.5)}


def _energy(params, x):
    T, V = load_model().energy(x[:2], x[2:], params.vector())
    return T, V


def _cross(a, b):
    return a[0] * b[1] - a[1] * b[0]


def _bodies(params, x, stance):
    """(mass, inertia, position, velocity, angular rate) of hip and legs, written out by hand.

    ``stance`` 0 or 1 is the leg that rolls; the hip's position is taken with that foot's contact
    point at x = 0 (only differences of positions enter the momenta).
    """
    R, l, b = params.radius, params.leg_length, params.leg_com
    th, w = x[:2], x[2:]
    s, ws = th[stance], w[stance]
    hip = np.array([-R * s - (l - R) * math.sin(s), R + (l - R) * math.cos(s)])
    hip_v = np.array([-(R + (l - R) * math.cos(s)) * ws, -(l - R) * math.sin(s) * ws])
    out = [(params.hip_mass, 0.0, hip, hip_v, 0.0)]
    for i in range(2):
        u = np.array([math.sin(th[i]), -math.cos(th[i])])
        du = np.array([math.cos(th[i]), math.sin(th[i])]) * w[i]
        out.append((params.leg_mass, params.leg_inertia, hip + b * u, hip_v + b * du, w[i]))
    return out, hip


def _momentum_about(bodies, point, which=None):
    total = 0.0
    for k, (m, inertia, r, v, w) in enumerate(bodies):
        if which is None or k in which:
            total += m * _cross(r - point, v) + inertia * w
    return total


# --- single support ----------------------------------------------------------------------------------

@pytest.mark.parametrize("radius", [0.0, 0.5])
def test_energy_is_conserved_in_single_support(gaits, radius):
    params = gaits[radius].params
    x0 = walk.full_state(gaits[radius].state)
    status, _, x1 = walk.single_support(params, x0)
    assert status == "ok"
    e0, e1 = sum(_energy(params, x0)), sum(_energy(params, x1))
    # RK4 with dt = 2 ms over ~0.7 s: the drift measured is ~4e-12 of the kinetic energy;
    # 1e-9 relative leaves room and still catches any missing term of the equations of motion.
    assert abs(e1 - e0) < 1e-9 * abs(_energy(params, x0)[0])


@pytest.mark.parametrize("radius", [0.0, 0.5])
def test_energy_lost_at_heel_strike_equals_potential_energy_released(gaits, radius):
    gait = gaits[radius]
    params = gait.params
    step = walk.step_map(params, gait.state)
    after = walk.heel_strike(params, step.pre)
    lost = _energy(params, step.pre)[0] - _energy(params, after[:4])[0]
    # on a period-one gait every mass moves one step length down the slope per step
    released = params.total_mass * params.gravity * math.sin(params.slope) * walk.step_length(params, gait.state, step.pre)
    assert lost > 0
    assert lost == pytest.approx(released, rel=1e-8)


# --- heel strike -------------------------------------------------------------------------------------

def goswami_impact(params, pre):
    """Goswami, Thuilot & Espiau (1998): Q+(alpha) q'+ = Q-(alpha) q'-, q = [theta_ns, theta_s],
    a = foot -> leg mass, b = hip -> leg mass, alpha the half inter-leg angle (point feet)."""
    m, mh, l, b = params.leg_mass, params.hip_mass, params.leg_length, params.leg_com
    a = l - b
    c = math.cos(pre[1] - pre[0])  # cos(2 alpha)
    q_minus = np.array([[-m * a * b, -m * a * b + (mh * l**2 + 2 * m * a * l) * c], [0.0, -m * a * b]])
    q_plus = np.array([[m * b * (b - l * c), m * l * (l - b * c) + m * a**2 + mh * l**2], [m * b**2, -m * b * l * c]])
    rates_minus = np.array([pre[3], pre[2]])  # (non-support, support) = (swing, stance)
    return np.linalg.solve(q_plus, q_minus @ rates_minus)


@pytest.mark.parametrize("pre", [
    (-0.155, 0.155, -0.90, 0.40),
    (-0.30, 0.30, -1.40, 0.10),
    (-0.08, 0.12, -0.50, 0.90),  # legs not symmetric: the formula only needs their angles
])
def test_point_foot_impact_equals_goswamis_closed_form(pre):
    params = DEFAULT.replace(radius=0.0)
    after = walk.heel_strike(params, np.array(pre))
    expected = goswami_impact(params, pre)  # (new non-support, new support)
    assert after[0] == pre[1] and after[1] == pre[0]
    # both solve 2x2 linear systems of O(10) entries: round-off agreement
    np.testing.assert_allclose([after[3], after[2]], expected, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("radius", [0.1, 0.5, 0.8])
def test_arc_foot_impact_conserves_angular_momenta(radius):
    params = DEFAULT.replace(radius=radius, leg_inertia=0.05)
    pre = np.array([-0.2, 0.2, -1.1, 0.3])
    after = walk.heel_strike(params, pre)
    before_bodies, hip = _bodies(params, pre, stance=0)
    # after the strike the landing leg (old index 1) rolls; relabel back to the old indices
    relabelled = np.array([after[1], after[0], after[3], after[2]])
    after_bodies, hip_after = _bodies(params, relabelled, stance=1)
    shift = hip - hip_after  # same instant, same positions: align the two frames' origins
    after_bodies = [(m, i, r + shift, v, w) for m, i, r, v, w in after_bodies]
    contact = hip + (params.leg_length - params.radius) * np.array([math.sin(pre[1]), -math.cos(pre[1])])
    contact[1] = 0.0
    # whole system about the new contact point (the only impulse acts there)
    assert _momentum_about(after_bodies, contact) == pytest.approx(_momentum_about(before_bodies, contact), rel=1e-12)
    # the trailing leg (index 1 in the bodies: old stance) about the hip (it is released)
    assert _momentum_about(after_bodies, hip, which={1}) == pytest.approx(
        _momentum_about(before_bodies, hip, which={1}), rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("seed", range(5))
def test_heel_strike_never_creates_energy(seed):
    rng = np.random.default_rng(seed)
    params = DEFAULT.replace(radius=float(rng.uniform(0, 0.9)), leg_inertia=float(rng.uniform(0, 0.2)))
    a = float(rng.uniform(0.05, 0.5))
    pre = np.array([-a, a, -rng.uniform(0.2, 2.0), rng.uniform(-1.0, 2.0)])
    after = walk.heel_strike(params, pre)
    assert _energy(params, after[:4])[0] <= _energy(params, pre)[0] + 1e-12


@pytest.mark.parametrize("radius", [0.0, 0.5])
def test_gait_impacts_are_admissible(gaits, radius):
    step = walk.step_map(gaits[radius].params, gaits[radius].state)
    assert step.ok
    assert step.impulse[1] > 0       # the slope pushes on the landing foot
    assert step.trailing_vy > 0      # the trailing foot leaves the slope


# --- gaits and modes ---------------------------------------------------------------------------------

@pytest.mark.parametrize("radius", [0.0, 0.5])
def test_gait_is_a_fixed_point(gaits, radius):
    gait = gaits[radius]
    assert gait.found
    step = walk.step_map(gait.params, gait.state)
    assert np.max(np.abs(step.next - gait.state)) < 1e-10


@pytest.mark.parametrize("radius", [0.0, 0.5])
def test_eigenvalues_do_not_depend_on_the_difference_step(gaits, radius):
    values = [np.sort_complex(walk.modes(gaits[radius], rel_step=h).eigenvalues) for h in (1e-5, 1e-6, 1e-7)]
    # central differences: truncation ~h^2, round-off and the RK4 event location ~1e-13/h; both
    # below 1e-6 over these three steps
    for v in values[1:]:
        np.testing.assert_allclose(v, values[0], atol=1e-6)


def test_speed_mode_is_aligned_with_the_family_and_rises_with_the_radius(gaits):
    at_half = walk.modes(gaits[0.5])
    assert at_half.alignment > 0.95
    assert abs(at_half.speed_mode.imag) < 1e-12
    at_more = walk.modes(walk.gait_at(DEFAULT.replace(radius=0.6)))
    assert abs(at_more.speed_mode) > abs(at_half.speed_mode)
    assert abs(at_more.totter_mode) < abs(at_half.totter_mode)


def test_where_the_branch_has_ended_no_gait_is_reported():
    gait = walk.gait_at(DEFAULT.replace(radius=0.9))
    assert not gait.found and gait.status == "no_gait"
    assert 0.5 < gait.branch_end < 0.9


def test_basin_contains_the_gait_and_its_edges_bracket_a_failure(gaits):
    gait = gaits[0.5]
    low, high = walk.basin_edges(gait, 20)
    assert low < 1.0 < high
    assert walk.survives(gait, low, 20)
    assert high == walk.SOLVER_SETTINGS["basin_max_scale"] or walk.survives(gait, high, 20)
    assert not walk.survives(gait, low - 2 * walk.SOLVER_SETTINGS["basin_tol"], 20)


def test_a_gait_does_not_depend_on_what_was_computed_before():
    # sweep points run in any order on any worker: the continuation path is fixed by the point
    target = DEFAULT.replace(radius=0.33)

    def clear():
        for cached in (walk._seed, walk._on_slope, walk._radius_node):
            cached.cache_clear()

    clear()
    fresh = walk.gait_at(target).state
    clear()
    walk.gait_at(DEFAULT.replace(radius=0.5))
    walk.gait_at(DEFAULT.replace(radius=0.1, slope=0.004))
    after_others = walk.gait_at(target).state
    np.testing.assert_array_equal(fresh, after_others)
