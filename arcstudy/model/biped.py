"""Numeric model of the biped for one set of physical parameters.

``Biped(robot)`` wraps the generated functions (``codegen``) with the parameter vector bound, and
adds what is linear algebra rather than symbolics: the impact map with its two cases, the leg swap
and the conversion between single-support and 7-coordinate velocities.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .codegen import load_generated
from .params import RobotParams

#: Input matrix of the single-support model: the four joints are actuated, th3 is not.
B = np.vstack([np.eye(4), np.zeros((1, 4))])

#: Leg swap on q = [l1, l2, th1, th2, th3]: the swing leg becomes the stance leg, and th3 becomes the
#: absolute angle of the old swing leg, th3 + th2 - th1. The same matrix maps the velocities.
LEG_SWAP = np.array([
    [0.0, 1.0, 0.0, 0.0, 0.0],
    [1.0, 0.0, 0.0, 0.0, 0.0],
    [0.0, 0.0, 0.0, 1.0, 0.0],
    [0.0, 0.0, 1.0, 0.0, 0.0],
    [0.0, 0.0, -1.0, 1.0, 1.0],
])


@dataclass
class ImpactResult:
    """Outcome of the impact map for one pre-impact state.

    Attributes
    ----------
    q, dq : ndarray (5,)
        Post-impact state in the *new* single-support coordinates (after the leg swap) [m, rad; m/s, rad/s].
    dq_unswapped : ndarray (5,)
        Post-impact joint velocities before the leg swap.
    dqe_plus : ndarray (7,)
        Post-impact velocity of the 7-coordinate model (before the swap).
    case : str
        ``"both_stay"`` (both feet stay on the ground) or ``"lift_off"`` (the old stance foot takes off).
    impulses : ndarray (2, 2)
        Ground impulses [[Ix1, Iy1], [Ix2, Iy2]] on the old stance (1) and swing (2) foot [N s].
    admissible : bool
        Whether an admissible case was found (positive vertical impulses, friction cones, lift-off
        foot leaving the ground).
    reason : str
        ``""`` when admissible, else why not.
    kinetic_before, kinetic_after : float
        Kinetic energy [J].
    old_stance_lift_speed : float
        Vertical speed of the old stance foot's contact point after the impact [m/s].
    """

    q: np.ndarray
    dq: np.ndarray
    dq_unswapped: np.ndarray
    dqe_plus: np.ndarray
    case: str
    impulses: np.ndarray
    admissible: bool
    reason: str
    kinetic_before: float
    kinetic_after: float
    old_stance_lift_speed: float

    @property
    def friction_required(self) -> float:
        """Smallest Coulomb coefficient that keeps every foot on the ground from slipping [-]."""
        legs = (0, 1) if self.case == "both_stay" else (1,)
        ratios = [abs(ix) / iy if iy > 0 else float("inf") for ix, iy in self.impulses[list(legs)]]
        return float(max(ratios))


class Biped:
    """The planar five-link biped with circular-arc feet, for one ``RobotParams``.

    Parameters
    ----------
    robot : RobotParams
        Physical parameters; ``robot.radius`` is the foot radius R [m].
    """

    def __init__(self, robot: RobotParams):
        self.robot = robot
        self.p = robot.vector()
        self.gen, self.load_info = load_generated()
        self.total_mass = robot.total_mass

    # --- single support -----------------------------------------------------------------
    def mass_matrix(self, q):
        """D(q), 5x5, symmetric positive definite [kg, kg m, kg m^2]."""
        return np.array(self.gen.mass_matrix(q, self.p)).reshape(5, 5)

    def bias(self, q, dq):
        """H(q, q'): Coriolis, centrifugal and gravity terms [N, N m]."""
        return np.array(self.gen.bias(q, dq, self.p))

    def accelerations(self, q, dq, torques):
        """q'' = D^-1 (B Gamma - H) in single support."""
        return np.linalg.solve(self.mass_matrix(q), B @ np.asarray(torques, float) - self.bias(q, dq))

    def energy(self, q, dq):
        """(kinetic, potential) energy [J]; potential zero at ground level."""
        return tuple(self.gen.energy(q, dq, self.p))

    def com(self, q):
        """Centre of mass (x_G, y_G) in the step's frame [m]."""
        return np.array(self.gen.com(q, self.p))

    def com_jacobian(self, q):
        return np.array(self.gen.com_jacobian(q, self.p)).reshape(2, 5)

    def com_velocity(self, q, dq):
        """(x_G', y_G') [m/s]."""
        return self.com_jacobian(q) @ np.asarray(dq, float)

    def com_acceleration(self, q, dq, ddq):
        """(x_G'', y_G'') [m/s^2]."""
        return self.com_jacobian(q) @ np.asarray(ddq, float) + np.array(self.gen.com_accel_bias(q, dq, self.p))

    def ground_reaction(self, q, dq, ddq):
        """Stance-foot ground reaction (R_x, R_y) = M (x_G'', y_G'' + g) [N] (eq. 60)."""
        acc = self.com_acceleration(q, dq, ddq)
        return self.total_mass * np.array([acc[0], acc[1] + self.robot.gravity])

    def momentum_row(self, q):
        """S(q) such that sigma_N = S(q) q' is the angular momentum about the contact point [kg m^2/s]."""
        return np.array(self.gen.momentum_row(q, self.p))

    def contact_point(self, q):
        """Stance contact point N = (-R th3, 0) [m]."""
        return np.array([-self.robot.radius * q[4], 0.0])

    def swing_foot(self, q):
        """Lowest point of the swing foot's arc (x, height) [m]."""
        return np.array(self.gen.swing_foot(q, self.p))

    def swing_foot_velocity(self, q, dq):
        return np.array(self.gen.swing_foot_jacobian(q, self.p)).reshape(2, 5) @ np.asarray(dq, float)

    def hip(self, q):
        return np.array(self.gen.hip(q, self.p))

    # --- 7 coordinates and the impact -----------------------------------------------------
    def extended_state(self, q, dq):
        """(qe, qe') = ([q, x_H, y_H], [q', x_H', y_H']) of a single-support state."""
        q = np.asarray(q, float)
        dq = np.asarray(dq, float)
        hip = self.hip(q)
        dhip = np.array(self.gen.hip_jacobian(q, self.p)).reshape(2, 5) @ dq
        return np.concatenate([q, hip]), np.concatenate([dq, dhip])

    def mass_matrix_ext(self, qe):
        return np.array(self.gen.mass_matrix_ext(qe, self.p)).reshape(7, 7)

    def contact_jacobians_ext(self, qe):
        """Rolling-contact Jacobians of leg 1 and leg 2, each 2x7 (rows: x, y of the contact point)."""
        J = np.array(self.gen.contact_jacobians_ext(qe, self.p)).reshape(4, 7)
        return J[:2], J[2:]

    def impact(self, q, dq, friction: float = float("inf")) -> ImpactResult:
        """Inelastic, non-slipping impact of the swing foot, then the leg swap (``MODEL.md`` §2).

        Tries the case where both feet stay on the ground; if the old stance foot's vertical
        impulse comes out negative, uses the case where it lifts off (its impulse is zero). The
        case is admissible when the vertical impulses of the feet on the ground are positive,
        inside the friction cone, and a lifting foot moves upward.

        Parameters
        ----------
        q, dq : array_like (5,)
            Pre-impact state in the old single-support coordinates.
        friction : float
            Coulomb coefficient for the friction-cone test [-].
        """
        qe, dqe = self.extended_state(q, dq)
        De = self.mass_matrix_ext(qe)
        J1, J2 = self.contact_jacobians_ext(qe)
        kinetic_before = 0.5 * dqe @ De @ dqe

        def solve(J):
            m = J.shape[0]
            kkt = np.zeros((7 + m, 7 + m))
            kkt[:7, :7] = De
            kkt[:7, 7:] = -J.T
            kkt[7:, :7] = J
            rhs = np.concatenate([De @ dqe, np.zeros(m)])
            sol = np.linalg.solve(kkt, rhs)
            return sol[:7], sol[7:]

        dqe_both, imp_both = solve(np.vstack([J1, J2]))
        impulses = imp_both.reshape(2, 2)
        case = "both_stay"
        dqe_plus = dqe_both
        if impulses[0, 1] < 0.0:
            dqe_plus, imp2 = solve(J2)
            impulses = np.array([[0.0, 0.0], imp2])
            case = "lift_off"
        lift_speed = float((J1 @ dqe_plus)[1])

        reason = ""
        on_ground = (0, 1) if case == "both_stay" else (1,)
        for leg in on_ground:
            ix, iy = impulses[leg]
            if iy <= 0.0:
                reason = f"impact: vertical impulse of foot {leg + 1} is not positive ({iy:.3g} N s)"
            elif abs(ix) > friction * iy:
                reason = (f"impact: impulse of foot {leg + 1} leaves the friction cone "
                          f"(|Ix|/Iy = {abs(ix) / iy:.3g} > {friction:g})")
            if reason:
                break
        if not reason and case == "lift_off" and lift_speed <= 0.0:
            reason = ("impact: neither case is consistent (held, the old stance foot would be pulled "
                      "down; released, it would move into the ground)")

        dq_plus = dqe_plus[:5]
        return ImpactResult(
            q=LEG_SWAP @ np.asarray(q, float),
            dq=LEG_SWAP @ dq_plus,
            dq_unswapped=dq_plus,
            dqe_plus=dqe_plus,
            case=case,
            impulses=impulses,
            admissible=not reason,
            reason=reason,
            kinetic_before=float(kinetic_before),
            kinetic_after=float(0.5 * dqe_plus @ De @ dqe_plus),
            old_stance_lift_speed=lift_speed,
        )
