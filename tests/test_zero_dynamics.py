"""The compiled integrator's right-hand side by the zero dynamics equals the full plant's solution.

Under the computed-torque law (eqs. 21-22) the compiled integrator finds q'' from the unactuated
row of the dynamics alone (``sim.kernels.biped.accelerations``), without D's other rows or a solve. The
independent route is the plant itself: the torques the controller applies (``closed_loop_outputs``),
then ``D q'' = B Gamma - H`` solved by numpy with D and H of the Python-generated model. They agree
to round-off (tolerance 1e-11 relative to the largest |q''|: a 5x5 solve with D's condition number
~1e3 loses ~3 digits of 1e-16).
"""

import numpy as np
import pytest

from arcstudy.model.biped import B
from arcstudy.sim.hybrid import cycle_start_state, simulator_class


def _states(g, count, seed):
    """States on and off the path near the start of a step, with random output errors and rates."""
    rng = np.random.default_rng(seed)
    states = []
    for _ in range(count):
        q, dq = cycle_start_state(g.biped, g.path, g.map.xi_c * rng.uniform(0.5, 1.5),
                                  h_error=rng.normal(0.0, 0.02, 4), dh_error=rng.normal(0.0, 0.2, 4))
        q = q + np.r_[0.0, 0.0, 0.0, 0.0, rng.uniform(-0.3, 0.0)]  # along the step
        states.append(np.concatenate([q, dq]))
    return states


@pytest.mark.parametrize("radius", [0.0, 0.5])
@pytest.mark.parametrize("torque_free", [False, True])
def test_zero_dynamics_right_hand_side_is_the_plant_solution(gaits, radius, torque_free):
    g = gaits(radius)
    sim = simulator_class("fast")(g.biped, g.path, torque_free=torque_free)
    integ = sim.integrator
    for x in _states(g, 20, seed=13 + int(10 * radius)):
        f = integ.kernels.integrator_rhs(x, *integ.arguments)
        torques, ddq_loop, _ = integ.closed_loop(x[:5], x[5:])
        D = g.biped.mass_matrix(x[:5])
        H = g.biped.bias(x[:5], x[5:])
        ddq_plant = np.linalg.solve(D, B @ torques - H)
        scale = np.max(np.abs(ddq_plant))
        np.testing.assert_array_equal(f[:5], x[5:])
        assert np.max(np.abs(f[5:] - ddq_plant)) <= 1e-11 * scale
        assert np.max(np.abs(ddq_loop - ddq_plant)) <= 1e-11 * scale
        if torque_free:
            np.testing.assert_array_equal(torques, 0.0)

