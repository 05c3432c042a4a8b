"""Impacts with Coulomb friction at both feet: each foot sticks, slides or lifts.

The references are independent of the mode enumeration: the held impact of the frictionless-limit
model (mu -> inf), the De-orthogonal projection onto the contact constraints (a frictionless slide
is the kinetic-energy-minimising velocity among those that keep the feet on the ground: Gauss'
principle for an inelastic impact with ideal constraints), the energy balance of an impulse
(impacts never create energy) and Coulomb's complementarity conditions themselves.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from arcstudy.control.reference import configuration
from arcstudy.model.biped import Biped
from arcstudy.model.params import GaitParams, RobotParams
from arcstudy.studies.common import prepare

#: Complementarity and constraint residuals are linear-algebra round-off: 1e-10 of the velocity scale.
TOL = 1e-10


def double_support(step, torso, leg=0.8):
    return configuration(np.array([step, torso, leg, leg]), -step / 2)


states = dict(radius=st.floats(0.0, 1.2), step=st.floats(0.06, 0.5), torso=st.floats(-0.2, 0.2),
              dq=st.lists(st.floats(-3, 3), min_size=4, max_size=4), dth3=st.floats(-3, -0.05))


def _jacobians(biped, q):
    qe = np.concatenate([q, biped.hip(q)])
    return biped.contact_jacobians_ext(qe)


def assert_complementarity(biped, q, dq, imp, mus):
    """Each foot's impulse and post-impact contact velocity fit its mode, to TOL."""
    J1, J2 = _jacobians(biped, q)
    qe, dqe = biped.extended_state(q, dq)
    scale = max(np.max(np.abs(dqe)), 1.0)
    # impulses at the impulse scale: the largest momentum of the pre-impact state [N s]
    tol_i = TOL * max(np.max(np.abs(biped.mass_matrix_ext(qe) @ dqe)), 1.0)
    for leg, J, mode, mu in ((1, J2, imp.modes[0], mus[0]), (0, J1, imp.modes[1], mus[1])):
        v = J @ imp.dqe_plus
        ix, iy = imp.impulses[leg]
        assert abs(iy * v[1]) <= TOL * scale * max(abs(iy), 1.0)  # normal complementarity
        if mode == "stick":
            np.testing.assert_allclose(v, 0.0, atol=TOL * scale)
            assert iy >= -tol_i and abs(ix) <= mu * iy + tol_i
        elif mode == "slide":
            assert abs(v[1]) <= TOL * scale and iy >= -tol_i
            # tangential impulse on the cone's edge, opposing the slip (maximal dissipation)
            assert ix == pytest.approx(-np.sign(v[0]) * mu * iy, abs=tol_i)
            assert ix * v[0] <= tol_i * scale
        else:
            np.testing.assert_allclose(imp.impulses[leg], 0.0, atol=0)
            assert v[1] >= -TOL * scale


@settings(max_examples=80, deadline=None, derandomize=True)
@given(**states, mu_landing=st.floats(0.0, 2.0), mu_trailing=st.floats(0.0, 2.0))
def test_friction_impact_never_creates_energy_and_each_mode_is_complementary(
        radius, step, torso, dq, dth3, mu_landing, mu_trailing):
    biped = Biped(RobotParams(radius=radius))
    q = double_support(step, torso)
    dq = np.array([*dq, dth3])
    imp = biped.impact(q, dq, friction=(mu_landing, mu_trailing))
    if not imp.consistent:
        assert imp.failure == "impact_inadmissible" and not imp.admissible
        return
    assert imp.kinetic_after <= imp.kinetic_before * (1 + 1e-12) + 1e-12
    assert_complementarity(biped, q, dq, imp, (mu_landing, mu_trailing))
    assert imp.admissible == (imp.modes[0] == "stick")
    if imp.modes[0] == "slide":
        assert imp.failure == "slip"


@settings(max_examples=60, deadline=None, derandomize=True)
@given(**states)
def test_large_friction_gives_the_held_impact(radius, step, torso, dq, dth3):
    """mu -> inf: the consistent mode pair and the impulses are those of the no-slip model."""
    biped = Biped(RobotParams(radius=radius))
    q = double_support(step, torso)
    dq = np.array([*dq, dth3])
    held = biped.impact(q, dq, friction=np.inf)
    big = biped.impact(q, dq, friction=1e9)
    if held.admissible:
        assert held.modes[1] in ("stick", "lift") and held.case in ("both_stay", "lift_off")
        assert big.modes == held.modes
        np.testing.assert_allclose(big.dqe_plus, held.dqe_plus, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(big.impulses, held.impulses, rtol=1e-9, atol=1e-9)


def gauss_projection(biped, q, dq, rows):
    """Velocity that minimises the kinetic energy of the change among those with rows @ v = 0."""
    qe, dqe = biped.extended_state(q, dq)
    De = biped.mass_matrix_ext(qe)
    _, _, vt = np.linalg.svd(rows)
    N = vt[rows.shape[0]:].T  # null space of the constraint rows
    return N @ np.linalg.solve(N.T @ De @ N, N.T @ De @ dqe)


@pytest.mark.parametrize("radius", [0.5, 0.6, 0.75])  # held, the trailing foot is pressed (D5)
def test_zero_friction_at_the_trailing_foot_is_a_frictionless_slide(radius):
    """Paper's gait, landing foot held, trailing foot frictionless: it slides with no tangential
    impulse, and the velocity is the projection onto {landing foot held, trailing foot on the ground}."""
    g = prepare(RobotParams(radius=radius), GaitParams())
    path, biped = g.path, g.biped
    q, dq = path.q(path.th3_f), -path.dq_dth3(path.th3_f)
    imp = biped.impact(q, dq, friction=(np.inf, 0.0))
    assert imp.modes == ("stick", "slide")
    assert imp.impulses[0, 0] == 0.0
    J1, J2 = _jacobians(biped, q)
    expected = gauss_projection(biped, q, dq, np.vstack([J2, J1[1:]]))
    np.testing.assert_allclose(imp.dqe_plus, expected, rtol=1e-10, atol=1e-12)
    assert_complementarity(biped, q, dq, imp, (np.inf, 0.0))


def test_paper_gait_trailing_foot_slides_and_landing_foot_needs_more_than_0p6():
    """R = 0.5: held, the nearly unloaded trailing foot 'needs' ~10 (an artefact, D6); with
    mu = 0.6 it slides with a tiny impulse, while the landing foot needs ~0.93 and slips."""
    g = prepare(RobotParams(radius=0.5), GaitParams())
    path, biped = g.path, g.biped
    q, dq = path.q(path.th3_f), -path.dq_dth3(path.th3_f)
    held = biped.impact(q, dq)
    assert held.case == "both_stay" and held.friction_trailing > 5
    relaxed = biped.impact(q, dq, friction=(np.inf, 0.6))
    assert relaxed.modes == ("stick", "slide") and relaxed.admissible
    assert relaxed.friction_trailing == pytest.approx(0.6, rel=1e-12)
    assert relaxed.friction_landing == pytest.approx(held.friction_landing, rel=1e-2)
    real = biped.impact(q, dq, friction=0.6)
    assert real.modes[0] == "slide" and real.failure == "slip" and not real.admissible
    # a designer's view: the held landing's need, even outside the cone
    need = biped.impact(q, dq, friction=0.6, landing=("stick",))
    assert need.modes[0] == "stick" and need.friction_landing > 0.6


def test_consistent_pairs_are_listed():
    biped = Biped(RobotParams(radius=0.5))
    q = double_support(0.24, -0.018)
    imp = biped.impact(q, np.array([-0.2, 0.48, -1.0, 0.96, -1.0]), friction=0.8)
    assert imp.modes == imp.consistent[0]
    assert all(len(pair) == 2 for pair in imp.consistent)
