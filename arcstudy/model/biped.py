"""Numeric model of the biped for one set of physical parameters.

``Biped(robot)`` wraps the generated functions (``codegen``) with the parameter vector bound, and
adds what is linear algebra rather than symbolics: the impact map with its two cases, the leg swap
and the conversion between single-support and 7-coordinate velocities.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import impact_rule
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


#: The impact's rule (contact modes, their order, the consistency test and its tolerances, the
#: verdicts) lives in ``model.impact_rule``; its names are re-exported here, by name.
CONTACT_MODES = impact_rule.CONTACT_MODES
IMPACT_TOLERANCE = impact_rule.IMPACT_TOLERANCE
IMPACT_SCALE_FLOOR = impact_rule.IMPACT_SCALE_FLOOR
LEGACY_CASES = impact_rule.LEGACY_CASES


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
        ``"both_stay"`` (both feet held), ``"lift_off"`` (landing foot held, the old stance foot
        takes off), else the mode pair ``"landing/trailing"`` (for example ``"stick/slide"``).
    impulses : ndarray (2, 2)
        Ground impulses [[Ix1, Iy1], [Ix2, Iy2]] on the old stance (1) and swing (2) foot [N s].
    admissible : bool
        Whether a consistent mode pair was found and the landing foot holds.
    reason : str
        ``""`` when admissible, else why not.
    kinetic_before, kinetic_after : float
        Kinetic energy [J].
    old_stance_lift_speed : float
        Vertical speed of the old stance foot's contact point after the impact [m/s].
    modes : tuple of str
        (landing foot's mode, trailing foot's mode), each one of ``CONTACT_MODES``.
    consistent : tuple
        Every consistent mode pair found (the one used is the first in the order of preference:
        landing foot stick, slide, lift; then trailing foot stick, lift, slide).
    failure : str
        ``""``, ``"slip"`` (the landing foot slides: the new stance foot would slip) or
        ``"impact_inadmissible"`` (no consistent mode pair).
    contact_velocities : ndarray (2, 2)
        Post-impact velocities of the contact points [[vx1, vy1], [vx2, vy2]] [m/s].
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
    modes: tuple = ("stick", "stick")
    consistent: tuple = ()
    failure: str = ""
    contact_velocities: np.ndarray = None

    @property
    def friction_required(self) -> float:
        """Smallest Coulomb coefficient that keeps every *held* foot from slipping [-].

        The same as before friction at impact was modelled: the maximum over the held feet (both
        for ``both_stay``, the landing foot for ``lift_off``); a sliding foot does not count.
        """
        legs = [leg for leg, mode in ((1, self.modes[0]), (0, self.modes[1])) if mode == "stick"]
        if not legs:
            return 0.0
        ratios = [_ratio(*self.impulses[leg]) for leg in sorted(legs)]
        return float(max(ratios))

    @property
    def friction_landing(self) -> float:
        """|Ix|/Iy of the landing (swing) foot's impulse [-]."""
        return _ratio(*self.impulses[1])

    @property
    def friction_trailing(self) -> float:
        """|Ix|/Iy of the trailing (old stance) foot's impulse [-]; 0 when it lifts."""
        return _ratio(*self.impulses[0])


def _ratio(ix: float, iy: float) -> float:
    """|Ix|/Iy; 0 for a zero impulse, inf when the vertical impulse is not positive."""
    if ix == 0.0 and iy == 0.0:
        return 0.0
    return abs(ix) / iy if iy > 0 else float("inf")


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

    def impact(self, q, dq, friction: float = float("inf"), landing: tuple = CONTACT_MODES) -> ImpactResult:
        """Inelastic impact of the swing foot with Coulomb friction at both feet, then the leg swap (``docs/model.md`` §3).

        Each foot sticks (its contact point stops, its impulse inside the cone ``|Ix| <= mu Iy``),
        slides (it stops vertically, ``Ix = -mu Iy sign(vx+)``, moving the way the impulse opposes)
        or lifts (zero impulse, moving up). Every mode pair is solved as one linear system and
        checked for consistency; the first consistent pair in the order of preference is used
        (``ImpactResult.consistent`` lists them all). With ``friction = inf`` no foot slides and the result is the held
        impact with the old stance foot released when it would be pulled down (``docs/model.md`` §3).

        Parameters
        ----------
        q, dq : array_like (5,)
            Pre-impact state in the old single-support coordinates.
        friction : float or (float, float)
            Coulomb coefficient of both feet, or (landing, trailing) [-].
        landing : tuple of str
            Modes allowed for the landing foot. Without ``"slide"`` the landing foot's cone is not
            enforced: ``("stick",)`` gives the impulse a held landing needs even outside the cone,
            which is what a gait designer constrains.
        """
        qe, dqe = self.extended_state(q, dq)
        De = self.mass_matrix_ext(qe)
        J1, J2 = self.contact_jacobians_ext(qe)
        kinetic_before = 0.5 * dqe @ De @ dqe
        mu_landing, mu_trailing = friction_pair(friction)
        mask = impact_rule.landing_mask(landing)
        mu_landing = impact_rule.landing_friction(mu_landing, mask)
        mus = (mu_trailing, mu_landing)  # by leg: 0 = old stance (trailing), 1 = landing
        tol_v, tol_i = impact_rule.mode_tolerances(float(np.max(np.abs(dqe))), float(np.max(np.abs(De @ dqe))))
        solutions = []
        for mode2, dir2, mode1, dir1 in impact_rule.mode_attempts(mu_landing, mu_trailing, mask):
            mode1, mode2 = int(mode1), int(mode2)
            feet = ((J1, (CONTACT_MODES[mode1], dir1)), (J2, (CONTACT_MODES[mode2], dir2)))
            sol = _solve_modes(De, dqe, feet, mus)
            if sol is None:
                continue
            dqe_plus, impulses = sol
            v = np.array([J1 @ dqe_plus, J2 @ dqe_plus])
            if (impact_rule.mode_consistent(mode1, dir1, *impulses[0], *v[0], mu_trailing, tol_v, tol_i)
                    and impact_rule.mode_consistent(mode2, dir2, *impulses[1], *v[1], mu_landing, tol_v, tol_i)):
                solutions.append(((CONTACT_MODES[mode2], CONTACT_MODES[mode1]), dqe_plus, impulses, v))
        consistent = tuple(s[0] for s in solutions)
        held_impulses = None
        if solutions:
            modes, dqe_plus, impulses, v = solutions[0]
        else:
            held = ((J1, ("stick", 0.0)), (J2, ("stick", 0.0)))
            dqe_plus, held_impulses = _solve_modes(De, dqe, held, mus)
            impulses = held_impulses
            trailing = impact_rule.fallback_trailing_mode(held_impulses[0, 1])
            modes = ("stick", CONTACT_MODES[trailing])
            if trailing != impact_rule.MODE_STICK:
                dqe_plus, impulses = _solve_modes(De, dqe, ((J1, (modes[1], 0.0)), held[1]), mus)
            v = np.array([J1 @ dqe_plus, J2 @ dqe_plus])
        return impact_result(LEG_SWAP @ np.asarray(q, float), LEG_SWAP @ dqe_plus[:5], dqe_plus, impulses, v,
                             modes, consistent, held_impulses, mus, kinetic_before,
                             0.5 * dqe_plus @ De @ dqe_plus)


def impact_result(q_plus, dq_plus, dqe_plus, impulses, velocities, modes, consistent, held_impulses, mus,
                  kinetic_before, kinetic_after) -> ImpactResult:
    """The ``ImpactResult`` of a solved impact, with its failure and reason (one verdict for
    ``Biped.impact`` and the compiled impact of the fast engine).

    Parameters
    ----------
    q_plus, dq_plus : array_like (5,)
        Post-impact state after the leg swap.
    dqe_plus : array_like (7,)
        Post-impact velocity of the 7-coordinate model.
    impulses, velocities : array_like (2, 2)
        Impulses [N s] and post-impact contact-point velocities [m/s], by leg (0 = old stance).
    modes : (str, str)
        (landing, trailing) modes used.
    consistent : tuple
        Every consistent mode pair; empty when none was.
    held_impulses : array_like (2, 2) or None
        The held impact's impulses when no pair was consistent (for the reason).
    mus : (float, float)
        (trailing, landing) Coulomb coefficients [-].
    kinetic_before, kinetic_after : float
        Kinetic energy [J].
    """
    failure, reason = impact_rule.failure_reason(bool(consistent), CONTACT_MODES.index(modes[0]), held_impulses,
                                                 mus[1], mus[0])
    velocities = np.asarray(velocities, float)
    dqe_plus = np.asarray(dqe_plus, float)
    return ImpactResult(
        q=np.asarray(q_plus, float),
        dq=np.asarray(dq_plus, float),
        dq_unswapped=dqe_plus[:5],
        dqe_plus=dqe_plus,
        case=impact_rule.case_name(*modes),
        impulses=np.asarray(impulses, float),
        admissible=not failure,
        reason=reason,
        kinetic_before=float(kinetic_before),
        kinetic_after=float(kinetic_after),
        old_stance_lift_speed=float(velocities[0, 1]),
        modes=tuple(modes),
        consistent=tuple(consistent),
        failure=failure,
        contact_velocities=velocities,
    )


def friction_pair(friction):
    """(landing, trailing) Coulomb coefficients from one number or a pair [-]."""
    if np.ndim(friction) == 0:
        return float(friction), float(friction)
    landing, trailing = (float(f) for f in friction)
    return landing, trailing


def _solve_modes(De, dqe, feet, mus):
    """Post-impact velocity and impulses [[Ix1, Iy1], [Ix2, Iy2]] for one mode per foot.

    ``feet`` = ((J1, (mode, direction)), (J2, (mode, direction))); a sliding foot's impulse acts
    along ``e_y - direction mu e_x`` (direction = sign of its post-impact slip); ``mus`` are the
    feet's coefficients. Returns None when the system is singular.
    """
    columns, rows, unpack = [], [], []
    for (J, (mode, direction)), mu in zip(feet, mus):
        if mode == "stick":
            columns += [J[0], J[1]]
            rows += [J[0], J[1]]
            unpack.append(("stick", len(columns) - 2))
        elif mode == "slide":
            columns.append(J[1] - direction * mu * J[0])
            rows.append(J[1])
            unpack.append(("slide", len(columns) - 1, direction * mu))
        else:
            unpack.append(("lift",))
    m = len(columns)
    kkt = np.zeros((7 + m, 7 + m))
    kkt[:7, :7] = De
    if m:
        kkt[:7, 7:] = -np.array(columns).T
        kkt[7:, :7] = np.array(rows)
    rhs = np.concatenate([De @ dqe, np.zeros(m)])
    try:
        sol = np.linalg.solve(kkt, rhs)
    except np.linalg.LinAlgError:
        return None
    lam = sol[7:]
    impulses = np.zeros((2, 2))
    for leg, item in enumerate(unpack):
        if item[0] == "stick":
            impulses[leg] = lam[item[1]:item[1] + 2]
        elif item[0] == "slide":
            iy = lam[item[1]]
            impulses[leg] = (-item[2] * iy, iy)
    return sol[:7], impulses
