"""The impact map: inelastic, non-slipping, never creates energy, leaves the new stance foot at rest."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from arcstudy.control.reference import configuration
from arcstudy.model.biped import LEG_SWAP, Biped
from arcstudy.model.impact_rule import IMPACT_SCALE_FLOOR, IMPACT_TOLERANCE
from arcstudy.model.params import RobotParams


def double_support_configuration(step, torso, leg=0.8):
    return configuration(np.array([step, torso, leg, leg]), -step / 2)


@settings(max_examples=60, deadline=None)
@given(radius=st.floats(0.0, 1.4), step=st.floats(0.04, 0.5), torso=st.floats(-0.2, 0.2),
       dq=st.lists(st.floats(-3, 3), min_size=4, max_size=4), dth3=st.floats(-3, -0.05))
def test_impact_never_creates_energy_and_stops_the_new_stance_foot(radius, step, torso, dq, dth3):
    biped = Biped(RobotParams(radius=radius))
    q = double_support_configuration(step, torso)
    assert abs(biped.swing_foot(q)[1]) < 1e-12  # both feet on the ground
    dq = np.array([*dq, dth3])
    imp = biped.impact(q, dq)
    assert imp.kinetic_after <= imp.kinetic_before * (1 + 1e-12) + 1e-12
    qe = np.concatenate([q, biped.hip(q)])
    J1, J2 = biped.contact_jacobians_ext(qe)
    if imp.modes[0] == "lift":
        # the swing foot was moving up: no impact, the state is unchanged (test_friction_impact.py)
        assert (J2 @ biped.extended_state(q, dq)[1])[1] > 0 and not imp.admissible
        return
    np.testing.assert_allclose(J2 @ imp.dqe_plus, 0.0, atol=1e-10)
    if imp.case == "both_stay":
        np.testing.assert_allclose(J1 @ imp.dqe_plus, 0.0, atol=1e-10)
        # zero to round-off counts as held (R = l, zero dq: both contact points coincide): the round-off
        # of an impulse is the impact's tolerance at the momentum scale, IMPACT_TOLERANCE |De q'e|
        qe_, dqe_ = biped.extended_state(q, dq)
        momentum = np.abs(biped.mass_matrix_ext(qe_) @ dqe_).max()
        assert imp.impulses[0, 1] >= -IMPACT_TOLERANCE * max(IMPACT_SCALE_FLOOR, momentum)
    else:
        np.testing.assert_allclose(imp.impulses[0], 0.0)
    # after the leg swap, the new single-support model sees the same hip velocity: the new stance
    # foot rolls without slipping from the first instant
    biped_after = Biped(RobotParams(radius=radius))
    _, dqe_new = biped_after.extended_state(imp.q, imp.dq)
    np.testing.assert_allclose(dqe_new[5:], imp.dqe_plus[5:], atol=1e-10)
    # the swap keeps the configuration: in the new step's frame (origin moved so that the new
    # contact point is at -R th3_new) the hip is where it was
    offset = swing_contact_x(biped, q) - biped_after.contact_point(imp.q)[0]
    np.testing.assert_allclose(biped_after.hip(imp.q) + [offset, 0.0], qe[5:], atol=1e-12)


def swing_contact_x(biped, q):
    """x of the swing foot's contact point in double support: straight below its arc's centre."""
    phi2 = q[4] + q[3] - q[2]
    return biped.hip(q)[0] + (q[1] - biped.robot.radius) * np.sin(phi2)


def test_leg_swap_is_an_involution():
    np.testing.assert_allclose(LEG_SWAP @ LEG_SWAP, np.eye(5), atol=0)


@pytest.mark.parametrize("step", [0.04, 0.24, 0.4])
def test_angular_momentum_conserved_when_radius_equals_leg_length(step):
    """R = l: both contact points coincide (d = 0), so sigma about it is conserved (eq. 55)."""
    robot = RobotParams(radius=0.8, leg_length=0.8)
    biped = Biped(robot)
    q = double_support_configuration(step, -0.02)
    dq = np.array([0.3, -0.5, 0.4, -1.5, -1.0])
    # this velocity moves the swing foot up; hold the landing foot anyway (any impulse at the
    # common contact point conserves sigma about it)
    imp = biped.impact(q, dq, landing=("stick",))
    sigma_before = biped.momentum_row(q) @ dq
    sigma_after = biped.momentum_row(imp.q) @ imp.dq
    assert sigma_after == pytest.approx(sigma_before, rel=1e-12)


@pytest.mark.parametrize("radius", [0.0, 0.3, 0.7, 1.1])
def test_contact_distance_eq46(radius):
    step, leg = 0.3, 0.8
    biped = Biped(RobotParams(radius=radius, leg_length=leg))
    q = double_support_configuration(step, 0.0, leg)
    d = swing_contact_x(biped, q) - biped.contact_point(q)[0]
    assert d == pytest.approx(2 * (leg - radius) * np.sin(step / 2), abs=1e-14)


def test_friction_cone_is_checked():
    biped = Biped(RobotParams(radius=0.5))
    q = double_support_configuration(0.24, -0.018)
    dq = np.array([-0.2, 0.48, -1.0, 0.96, -1.0])
    loose = biped.impact(q, dq, friction=np.inf)
    assert loose.admissible
    tight = biped.impact(q, dq, friction=0.5 * loose.friction_required)
    # outside the cone the held case is not used: a foot slides (the landing one: a slip failure)
    assert loose.modes == ("stick", "stick") and "slide" in tight.modes
    assert tight.admissible == (tight.modes[0] == "stick")
    assert tight.failure == ("slip" if tight.modes[0] == "slide" else "")
