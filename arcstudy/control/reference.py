"""Controlled outputs and the reference path h_d(th3) (``docs/model.md`` §4, paper §6.1).

Outputs ``h = [th2 - th1, th3 - th1 + pi, l1, l2]``: the interlink angle, the absolute torso angle
and the two leg lengths. With th3 they fix the configuration (eq. 10):
``q = Q_H h + Q_TH3 th3 + q0``.

The reference is a quartic in th3 per output, ``h_d(th3) = a @ [1, th3, th3^2, th3^3, th3^4]``,
fixed by five conditions each: value and slope just before impact (th3_f), value at th3 = 0 (the
intermediate configuration) and value and slope just after impact (th3_i), the last two from the
impact map and the leg swap (eqs. 23–24), so that the post-impact state lies on the path.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.biped import CONTACT_MODES, Biped, ImpactResult
from ..model.params import GaitParams

#: dq/dh and dq/dth3 (eq. 10-11) for q = [l1, l2, th1, th2, th3].
Q_H = np.array([
    [0.0, 0.0, 1.0, 0.0],
    [0.0, 0.0, 0.0, 1.0],
    [0.0, -1.0, 0.0, 0.0],
    [1.0, -1.0, 0.0, 0.0],
    [0.0, 0.0, 0.0, 0.0],
])
Q_TH3 = np.array([0.0, 0.0, 1.0, 1.0, 1.0])
Q_0 = np.array([0.0, 0.0, np.pi, np.pi, 0.0])
#: h = H_Q q + h0
H_Q = np.array([
    [0.0, 0.0, -1.0, 1.0, 0.0],
    [0.0, 0.0, -1.0, 0.0, 1.0],
    [1.0, 0.0, 0.0, 0.0, 0.0],
    [0.0, 1.0, 0.0, 0.0, 0.0],
])
H_0 = np.array([0.0, np.pi, 0.0, 0.0])


def outputs(q):
    """h(q) = [interlink angle, torso angle, l1, l2] [rad, rad, m, m]."""
    return H_Q @ np.asarray(q, float) + H_0


def configuration(h, th3):
    """q from the outputs h and the stance-leg angle th3 (eq. 10); h may be (4,) or (4, N)."""
    h = np.asarray(h, float)
    th3 = np.asarray(th3, float)
    if h.ndim == 1:
        return Q_H @ h + Q_TH3 * th3 + Q_0
    return Q_H @ h + np.outer(Q_TH3, th3) + Q_0[:, None]


def _basis(th3, derivative=0):
    """[1, t, t^2, t^3, t^4] or its derivatives, as (5,) for a scalar or (5, N) for an array."""
    t = np.asarray(th3, float)
    powers = np.arange(5)
    coeff = np.ones(5)
    for k in range(derivative):
        coeff = coeff * np.clip(powers - k, 0, None)
    exps = np.clip(powers - derivative, 0, None)
    if t.ndim == 0:
        return coeff * t ** exps
    return coeff[:, None] * t[None, :] ** exps[:, None]


@dataclass
class ReferencePath:
    """A designed reference path and the impact it was designed through.

    Attributes
    ----------
    coeffs : ndarray (4, 5)
        ``a`` with ``h_d(th3) = a @ [1, th3, ..., th3^4]``.
    th3_i, th3_f : float
        Stance-leg angle just after / just before impact [rad] (``th3_i > th3_f``).
    delta_th3 : float
        th3'_i+ / th3'_f- across the impact [-] (eq. 25).
    impact : ImpactResult
        The impact from the designed pre-impact state (computed with th3'_f = -1 rad/s; the impact
        is linear in the velocity, so only the ratios and signs matter).
    final_slopes, initial_slopes : ndarray (4,)
        dh_d/dth3 at th3_f (given) and at th3_i (from the impact).
    conditions : dict
        The 20 design conditions, for checking.
    """

    coeffs: np.ndarray
    th3_i: float
    th3_f: float
    delta_th3: float
    impact: ImpactResult
    final_slopes: np.ndarray
    initial_slopes: np.ndarray
    conditions: dict

    def h(self, th3, derivative=0):
        """h_d or its th3-derivatives at th3 (scalar -> (4,), array -> (4, N))."""
        return self.coeffs @ _basis(th3, derivative)

    def q(self, th3):
        """Configuration on the path."""
        return configuration(self.h(th3), th3)

    def dq_dth3(self, th3):
        """dq/dth3 along the path (q' = dq_dth3 * th3')."""
        dh = self.h(th3, 1)
        return Q_H @ dh + (Q_TH3 if dh.ndim == 1 else Q_TH3[:, None])

    def d2q_dth3(self, th3):
        return Q_H @ self.h(th3, 2)


def design_reference(biped: Biped, gait: GaitParams, landing: tuple = CONTACT_MODES) -> ReferencePath:
    """Design the reference path for one robot and gait (20 conditions, 20 coefficients).

    The double-support configuration at impact has both legs of length ``leg_length`` and the
    interlink angle ``step_angle``; with equal legs and both feet on flat ground the legs are
    symmetric about the vertical, so ``th3_f = -step_angle / 2`` and ``th3_i = +step_angle / 2``.

    ``landing`` restricts the landing foot's contact modes at impact (``("stick",)``: the impulse a
    held landing needs, even outside the friction cone, which a gait optimiser constrains).
    Raises nothing on an inadmissible impact: the returned path's ``impact.admissible`` says so.
    """
    L = biped.robot.leg_length
    step = gait.step_angle
    th3_f = -0.5 * step
    h_f = np.array([step, gait.torso_angle, L, L])
    s_f = np.asarray(gait.final_slopes, float)
    q_f = configuration(h_f, th3_f)
    dq_f = -(Q_H @ s_f + Q_TH3)  # th3'_f = -1 rad/s: the robot walks forward
    impact = biped.impact(q_f, dq_f, friction=gait.friction, landing=landing)
    th3_i = float(impact.q[4])
    h_i = outputs(impact.q)
    delta_th3 = float(impact.dq[4] / dq_f[4])
    s_i = (H_Q @ impact.dq) / impact.dq[4]
    h_m = np.array([0.0, gait.torso_mid_ratio * gait.torso_angle,
                    L + gait.stance_extension, L - gait.swing_retraction])

    lhs = np.vstack([_basis(th3_f), _basis(th3_f, 1), _basis(0.0), _basis(th3_i), _basis(th3_i, 1)])
    rhs = np.vstack([h_f, s_f, h_m, h_i, s_i])
    coeffs = np.linalg.solve(lhs, rhs).T
    conditions = {"h_f": h_f, "s_f": s_f, "h_m": h_m, "h_i": h_i, "s_i": s_i}
    return ReferencePath(coeffs, th3_i, th3_f, delta_th3, impact, s_f, s_i, conditions)


def path_inertia(biped: Biped, path: ReferencePath, th3: float) -> float:
    """I_sigma(th3) = S(q) dq/dth3 on the path: sigma = I_sigma th3' about the contact point [kg m^2]."""
    return float(biped.momentum_row(path.q(th3)) @ path.dq_dth3(th3))


def state_on_path(biped: Biped, path: ReferencePath, th3: float, xi: float):
    """(q, q') on the path at ``th3``, moving forward (th3' < 0) with ``xi = sigma^2 / 2``
    [(kg m^2/s)^2]."""
    w = -np.sqrt(2.0 * xi) / path_inertia(biped, path, th3)
    return path.q(th3), path.dq_dth3(th3) * w
