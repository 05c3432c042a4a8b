"""Invariants of the single-support model that no parameter choice can tune away.

The independent route: positions of the five links written again here, in numpy, straight from the
geometry of docs/model.md §1, differentiated by central differences. The generated code must agree.
"""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from arcstudy.model.biped import Biped
from arcstudy.model.params import RobotParams

OTHER_ROBOT = RobotParams(leg_length=0.9, torso_mass=22.0, torso_inertia=0.8, torso_com=0.25,
                          thigh_mass=2.5, thigh_inertia=0.03, thigh_com=0.15,
                          shank_mass=0.7, shank_inertia=0.02, shank_com=0.3)


def random_configurations(rng, n, leg=0.8):
    return np.column_stack([
        rng.uniform(leg - 0.1, leg + 0.1, n), rng.uniform(leg - 0.1, leg + 0.1, n),
        np.pi + rng.uniform(-0.6, 0.6, n), np.pi + rng.uniform(-0.6, 0.6, n),
        rng.uniform(-0.5, 0.5, n),
    ])


def link_frames(q, robot):
    """(mass, inertia, CoM, angle) of each link, written independently of the derivation."""
    l1, l2, th1, th2, th3 = q
    R = robot.radius
    hip = np.array([-R * th3 - (l1 - R) * np.sin(th3), R + (l1 - R) * np.cos(th3)])
    alpha = th3 - th1 + np.pi
    out = [(robot.torso_mass, robot.torso_inertia,
            hip + robot.torso_com * np.array([-np.sin(alpha), np.cos(alpha)]), alpha)]
    for length, phi in ((l1, th3), (l2, th3 + th2 - th1)):
        down = np.array([np.sin(phi), -np.cos(phi)])
        out.append((robot.thigh_mass, robot.thigh_inertia, hip + robot.thigh_com * down, phi))
        out.append((robot.shank_mass, robot.shank_inertia, hip + (length - robot.shank_com) * down, phi))
    return out


def numeric_mass_matrix(q, robot, eps=1e-6):
    D = np.zeros((5, 5))
    base = link_frames(q, robot)
    for k, (mass, inertia, _, _) in enumerate(base):
        Jv = np.zeros((2, 5))
        Jw = np.zeros(5)
        for j in range(5):
            dq = np.zeros(5)
            dq[j] = eps
            plus, minus = link_frames(q + dq, robot)[k], link_frames(q - dq, robot)[k]
            Jv[:, j] = (plus[2] - minus[2]) / (2 * eps)
            Jw[j] = (plus[3] - minus[3]) / (2 * eps)
        D += mass * Jv.T @ Jv + inertia * np.outer(Jw, Jw)
    return D


@pytest.mark.parametrize("robot", [RobotParams(radius=r) for r in (0.0, 0.3, 0.8, 1.3)] + [OTHER_ROBOT.replace(radius=0.4)])
def test_mass_matrix_symmetric_positive_definite_and_matches_independent_kinematics(robot):
    biped = Biped(robot)
    rng = np.random.default_rng(1)
    for q in random_configurations(rng, 40, robot.leg_length):
        D = biped.mass_matrix(q)
        np.testing.assert_allclose(D, D.T, atol=1e-13)
        assert np.linalg.eigvalsh(D).min() > 1e-6
        # finite differences at 1e-6 are accurate to ~1e-9 relative
        np.testing.assert_allclose(D, numeric_mass_matrix(q, robot), rtol=1e-6, atol=1e-8)


def test_com_matches_independent_kinematics():
    robot = OTHER_ROBOT.replace(radius=0.6)
    biped = Biped(robot)
    for q in random_configurations(np.random.default_rng(2), 20, 0.9):
        frames = link_frames(q, robot)
        com = sum(m * r for m, _, r, _ in frames) / robot.total_mass
        np.testing.assert_allclose(biped.com(q), com, atol=1e-13)


def test_point_foot_limit():
    """R = 0: the contact point stays at the origin, the hip is at l1 (-sin th3, cos th3)."""
    biped = Biped(RobotParams(radius=0.0))
    for q in random_configurations(np.random.default_rng(3), 10):
        np.testing.assert_allclose(biped.contact_point(q), 0.0, atol=0)
        np.testing.assert_allclose(biped.hip(q), q[0] * np.array([-np.sin(q[4]), np.cos(q[4])]), atol=1e-14)


def unforced(biped):
    def rhs(_t, x):
        return np.concatenate([x[5:], biped.accelerations(x[:5], x[5:], np.zeros(4))])
    return rhs


@pytest.mark.parametrize("radius", [0.0, 0.5, 1.2])
def test_unforced_model_conserves_energy(radius):
    """No torques, no impacts: E = T + V is constant. Measured drift 6e-11 to 3e-9 J over 1.5 s
    (E ~ 159 J, rtol 1e-12), against a bound of 1e-8 x max(1, T0)."""
    biped = Biped(RobotParams(radius=radius))
    x0 = np.array([0.8, 0.78, np.pi + 0.1, np.pi - 0.15, 0.12, 0.3, -0.2, 0.5, -1.0, -0.9])
    sol = solve_ivp(unforced(biped), (0.0, 1.5), x0, method="DOP853", rtol=1e-12, atol=1e-12,
                    dense_output=True)
    assert sol.success
    energies = np.array([sum(biped.energy(x[:5], x[5:])) for x in sol.sol(np.linspace(0, 1.5, 200)).T])
    kinetic0 = biped.energy(x0[:5], x0[5:])[0]
    drift = np.max(np.abs(energies - energies[0]))
    assert drift < 1e-8 * max(1.0, kinetic0), drift
    # the motion is not trivial: the energy moved between kinetic and potential
    kinetic = np.array([biped.energy(x[:5], x[5:])[0] for x in sol.sol(np.linspace(0, 1.5, 50)).T])
    assert np.ptp(kinetic) > 0.1


@pytest.mark.parametrize("radius", [0.0, 0.4, 0.8, 1.3])
def test_angular_momentum_about_contact_point_obeys_newton_euler(radius):
    """sigma_N' = -M g (x_G + R th3) + M R y_G' th3' (eq. 32) for any torques.

    This is the law the analytic Poincaré map is built on; here it is checked on the full model
    (sigma_N' from S(q) q'' + (dS/dq q') q', dS/dq by central differences).
    """
    robot = RobotParams(radius=radius)
    biped = Biped(robot)
    rng = np.random.default_rng(4)
    M, g = robot.total_mass, robot.gravity
    for q in random_configurations(rng, 10):
        dq = rng.normal(size=5)
        ddq = biped.accelerations(q, dq, rng.normal(scale=20.0, size=4))
        eps = 1e-6
        dS = sum((biped.momentum_row(q + eps * e) - biped.momentum_row(q - eps * e)) / (2 * eps) * dq[k]
                 for k, e in enumerate(np.eye(5)))
        sigma_dot = biped.momentum_row(q) @ ddq + dS @ dq
        x_g = biped.com(q)[0]
        y_g_dot = biped.com_velocity(q, dq)[1]
        expected = -M * g * (x_g + radius * q[4]) + M * radius * y_g_dot * dq[4]
        assert sigma_dot == pytest.approx(expected, rel=1e-6, abs=1e-6)


def test_ground_reaction_balances_gravity_at_rest():
    biped = Biped(RobotParams(radius=0.5))
    q = np.array([0.8, 0.8, np.pi, np.pi, 0.0])
    # statics: torques that hold the robot still with the CoM above the contact point need th3'' = 0
    # only if x_G = -R th3; here just check R_y = M g when every acceleration is zero
    np.testing.assert_allclose(biped.ground_reaction(q, np.zeros(5), np.zeros(5)),
                               [0.0, biped.total_mass * 9.81], atol=1e-12)
