"""Controlled outputs and the reference path h_d(th3) (``docs/model.md`` §4, paper §6.1).

Outputs ``h = [th2 - th1, th3 - th1 + pi, l1, l2]``: the interlink angle, the absolute torso angle
and the two leg lengths. With th3 they fix the configuration (eq. 10):
``q = Q_H h + Q_TH3 th3 + q0``.

The reference is a quartic in th3 per output, ``h_d(th3) = a @ [1, th3, th3^2, th3^3, th3^4]``,
fixed by five conditions each: value and slope just before impact (th3_f), value at th3 = 0 (the
intermediate configuration) and value and slope just after impact (th3_i), the last two from the
impact map and the leg swap (eqs. 23–24), so that the post-impact state lies on the path.

``gait.extra_coefficients`` raises the degree to 4 + n with terms that keep those five conditions
(``extra_terms``, docs/decisions.md D100); the path is still stored and evaluated as monomial
coefficients, ``a`` of shape (4, degree + 1).
"""

from __future__ import annotations

import functools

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


@functools.lru_cache(maxsize=64)
def _basis_factors(derivative: int, degree: int) -> tuple[np.ndarray, np.ndarray]:
    """(the derivative's factors k (k-1) ..., the exponents) of ``_basis`` (read-only; cached: the
    path is evaluated ~10^5 times a terrain point, and building these dominated it)."""
    powers = np.arange(degree + 1)
    coeff = np.ones(degree + 1)
    for k in range(derivative):
        coeff = coeff * np.clip(powers - k, 0, None)
    exps = np.clip(powers - derivative, 0, None)
    coeff.flags.writeable = exps.flags.writeable = False
    return coeff, exps


def _basis(th3, derivative=0, degree=4):
    """[1, t, ..., t^degree] or its derivatives, as (degree+1,) for a scalar or (degree+1, N)."""
    t = np.asarray(th3, float)
    coeff, exps = _basis_factors(int(derivative), int(degree))
    if t.ndim == 0:
        return coeff * t ** exps
    return coeff[:, None] * t[None, :] ** exps[:, None]


def basis(th3, derivative=0, degree=4):
    """[1, t, ..., t^degree] or its ``derivative``-th derivative at th3: the rows of the path's
    design conditions (a scalar gives (degree+1,), an array (degree+1, N))."""
    return _basis(th3, derivative, degree)


#: Peak of |x (x^2 - 1)^2| over [-1, 1] (at x = 1/sqrt 5): the bump below is divided by it.
BUMP_PEAK = 16.0 / (25.0 * np.sqrt(5.0))


def extra_terms(th3_f: float, th3_i: float, n: int) -> np.ndarray:
    """Monomial coefficients (n, n + 5) of the higher-degree basis B_0 ... B_{n-1} of the path.

    ``B_k(t) = b(t) T_k(x)``, with ``x = (2 t - th3_i - th3_f) / (th3_i - th3_f)`` mapping the
    step onto [-1, 1], T_k the Chebyshev polynomial and ``b(t) = t (t - th3_f)^2 (t - th3_i)^2 /
    (BUMP_PEAK w^5)`` (w the half-width of the step), which vanishes at th3 = 0 and with its slope
    at both ends of the step: adding any B_k leaves the 20 design conditions as they were. Each B_k
    is dimensionless and at most ~1 in magnitude over the step (exactly 1 for B_0 on a symmetric
    step), so a coefficient is the size of its term in the output's unit [rad or m]. Row k holds
    B_k's coefficients of [1, t, ..., t^(k+5)], zero-padded to n + 5 columns.
    """
    P = np.polynomial.Polynomial
    half = 0.5 * (th3_i - th3_f)
    bump = P([0.0, 1.0]) * P([-th3_f, 1.0]) ** 2 * P([-th3_i, 1.0]) ** 2 / (BUMP_PEAK * half ** 5)
    out = np.zeros((n, n + 5))
    for k in range(n):
        term = bump * np.polynomial.Chebyshev.basis(k, domain=[th3_f, th3_i]).convert(kind=P)
        out[k, :k + 6] = term.coef
    return out


def extra_path_terms(extra_coefficients, th3_f: float, th3_i: float) -> np.ndarray:
    """Monomial coefficients (4, 5 + n) that ``gait.extra_coefficients`` (4 x n) add to the path:
    output i gains sum_k c[i][k] B_k(th3) (``extra_terms``)."""
    extra = np.asarray(extra_coefficients, float)
    return extra @ extra_terms(th3_f, th3_i, extra.shape[1])


@dataclass
class ReferencePath:
    """A designed reference path and the impact it was designed through.

    Attributes
    ----------
    coeffs : ndarray (4, degree + 1)
        ``a`` with ``h_d(th3) = a @ [1, th3, ..., th3^degree]`` (degree 4 without extra terms).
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
        return self.coeffs @ _basis(th3, derivative, self.degree)

    @property
    def degree(self) -> int:
        """Polynomial degree of h_d [-]."""
        return self.coeffs.shape[1] - 1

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
    """Design the reference path for one robot and gait (20 conditions, 20 coefficients, plus the
    ``gait.extra_coefficients`` terms, which keep them).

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
    if gait.extra_coefficients:  # terms that keep the 20 conditions (none: today's quartic, as it was)
        extra = extra_path_terms(gait.extra_coefficients, th3_f, th3_i)
        coeffs = np.pad(coeffs, ((0, 0), (0, extra.shape[1] - 5))) + extra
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
