"""The batched impact map (``model.impact_batch``) is ``Biped.impact`` state by state: the same rule
(mode pairs, consistency, fallback) solved for a whole batch at once."""

import math

import numpy as np
import pytest

from arcstudy.model import impact_batch
from arcstudy.model.biped import Biped, CONTACT_MODES
from arcstudy.model.params import GaitParams, RobotParams
from arcstudy.studies.common import prepare


@pytest.fixture(scope="module")
def states():
    """Pre-impact states around the paper's path at R = 0.5: configurations along the end of the
    step, velocities the path's plus random ones (so that the trailing foot is held, released or
    slides, and some states have no consistent mode at all)."""
    g = prepare(RobotParams(radius=0.5), GaitParams(), calibrate_xi=16.27)
    rng = np.random.default_rng(7)
    th3 = np.linspace(g.path.th3_f - 0.05, g.path.th3_f + 0.03, 40)
    q = g.path.q(th3).T
    dq = -1.2 * g.path.dq_dth3(th3).T + rng.normal(0.0, 1.5, (th3.size, 5))
    return g.biped, q, dq


@pytest.mark.parametrize("friction, landing", [(math.inf, CONTACT_MODES), (math.inf, ("stick",)),
                                               (0.3, ("stick",)), (0.3, CONTACT_MODES), ((0.8, 0.15), CONTACT_MODES)])
def test_batched_impacts_are_the_impact_maps(states, friction, landing):
    biped, q, dq = states
    got = impact_batch.impacts(biped, q, dq, friction=friction, landing=landing)
    want = [biped.impact(q[k], dq[k], friction=friction, landing=landing) for k in range(len(q))]
    assert np.array_equal(got["admissible"], [w.admissible for w in want])
    assert [CONTACT_MODES[m] for m in got["landing_mode"]] == [w.modes[0] for w in want]
    for k, w in enumerate(want):
        scale = max(1.0, float(np.max(np.abs(w.dq))))
        np.testing.assert_allclose(got["q"][k], w.q, atol=1e-14)
        np.testing.assert_allclose(got["dq"][k], w.dq, atol=1e-10 * scale)
        np.testing.assert_allclose(got["impulses"][k], w.impulses, atol=1e-10 * max(1.0, np.max(np.abs(w.impulses))))
        assert got["friction_landing"][k] == pytest.approx(w.friction_landing, rel=1e-9, abs=1e-12)
    # the batch exercises the rule (several mode pairs, the fallback where none is consistent)
    assert len({(w.modes, bool(w.consistent)) for w in want}) >= 3


def test_single_support_terms_for_a_batch_are_the_bipeds(states):
    biped, q, dq = states
    ddq = np.cos(np.arange(q.size)).reshape(q.shape)
    D, H = impact_batch.mass_matrices(biped, q), impact_batch.biases(biped, q, dq)
    J, S = impact_batch.com_jacobians(biped, q), impact_batch.momentum_rows(biped, q)
    R = impact_batch.ground_reactions(biped, q, dq, ddq)
    for k in range(len(q)):
        np.testing.assert_allclose(D[k], biped.mass_matrix(q[k]), rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(H[k], biped.bias(q[k], dq[k]), rtol=1e-13, atol=1e-12)
        np.testing.assert_allclose(J[k], biped.com_jacobian(q[k]), rtol=1e-13, atol=1e-14)
        np.testing.assert_allclose(S[k], biped.momentum_row(q[k]), rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(R[k], biped.ground_reaction(q[k], dq[k], ddq[k]), rtol=1e-12, atol=1e-10)


def test_a_robot_other_than_the_papers(states):
    """The batch takes the robot's own parameters (here a heavier torso on point feet)."""
    _, q, dq = states
    biped = Biped(RobotParams(radius=0.0, torso_mass=20.0))
    got = impact_batch.impacts(biped, q[:5], dq[:5])
    for k in range(5):
        np.testing.assert_allclose(got["dq"][k], biped.impact(q[k], dq[k]).dq, atol=1e-10 * np.max(np.abs(dq[k])))
