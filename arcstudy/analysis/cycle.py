"""Quantities of a motion on the constraint surface, evaluated along the step without simulating.

On the path, ``q = q_d(th3)``, ``q' = c th3'`` and ``q'' = c th3'' + c' th3'^2`` with

    th3'^2 = 2 xi / I_sigma^2,
    th3''  = (K1 + 2 K2 xi) / I_sigma^2 - 2 xi I_sigma' / I_sigma^3,

and ``xi(th3) = delta_ss(th3)^2 xi_start + V(th3)`` from the analytic solution. So the torques
(eq. 22), the actuator power, the ground reaction (eq. 60) and the CoM motion follow for any xi
by evaluation only. Used for the energy study (Fig 12), the basin's upper edge (Fig 10), the CoM
figures (Figs 5–6) and the profiles of Fig 7.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.polynomial import chebyshev as C

from ..control.reference import ReferencePath, state_on_path
from ..model.biped import Biped
from .poincare import DEFAULT_NODES, PoincareMap, path_quantities, spectral_operators


@dataclass
class PathProfile:
    """Along-path functions on a grid of th3 (from th3_i down to th3_f)."""

    th3: np.ndarray
    I_sigma: np.ndarray
    dI_sigma: np.ndarray
    y_g: np.ndarray
    dy_g: np.ndarray
    d2y_g: np.ndarray
    x_g: np.ndarray
    dx_g: np.ndarray
    d2x_g: np.ndarray
    K1: np.ndarray
    K2: np.ndarray
    delta_ss: np.ndarray
    V: np.ndarray


def path_profile(biped: Biped, path: ReferencePath, pm: PoincareMap, points: int = 401) -> PathProfile:
    """Sample the path's functions; CoM and I_sigma derivatives by Chebyshev differentiation."""
    th3 = np.linspace(path.th3_i, path.th3_f, points)
    pq = path_quantities(biped, path, th3)
    ops = spectral_operators(DEFAULT_NODES, 2)
    th_n = 0.5 * (path.th3_i + path.th3_f) + 0.5 * (path.th3_i - path.th3_f) * ops["x"]
    pn = path_quantities(biped, path, th_n)

    def series(name):
        return C.Chebyshev(ops["to_coeffs"] @ pn[name], domain=[path.th3_f, path.th3_i])

    xs, ys, Is = series("x_G"), series("y_G"), series("I_sigma")
    zd = pm.zd
    return PathProfile(
        th3=th3, I_sigma=pq["I_sigma"], dI_sigma=Is.deriv()(th3),
        y_g=pq["y_G"], dy_g=pq["dy_G"], d2y_g=ys.deriv(2)(th3),
        x_g=pq["x_G"], dx_g=xs.deriv()(th3), d2x_g=xs.deriv(2)(th3),
        K1=pq["K1"], K2=pq["K2"], delta_ss=zd.delta_ss(th3), V=zd.V(th3),
    )


def speeds(prof: PathProfile, xi):
    """(th3', th3'') along the path for xi(th3) (th3' < 0: walking forward)."""
    w2 = 2.0 * xi / prof.I_sigma ** 2
    ddth3 = (prof.K1 + 2.0 * prof.K2 * xi) / prof.I_sigma ** 2 - 2.0 * xi * prof.dI_sigma / prof.I_sigma ** 3
    return -np.sqrt(np.maximum(w2, 0.0)), ddth3, w2


def ground_reaction_coefficients(prof: PathProfile, M: float, g: float):
    """R = a + b xi(th3) along the path, for R_x and R_y [N] (eq. 60: R = M (a_G + g e_y))."""
    I2 = prof.I_sigma ** 2
    # a_G = d2G th3'^2 + dG th3''; th3'^2 = 2 xi / I^2; th3'' = (K1 + 2 K2 xi)/I^2 - 2 xi I'/I^3
    def coeffs(d1, d2, offset):
        a = M * (offset + d1 * prof.K1 / I2)
        b = M * (2.0 * d2 / I2 + d1 * (2.0 * prof.K2 / I2 - 2.0 * prof.dI_sigma / prof.I_sigma ** 3))
        return a, b
    return coeffs(prof.dx_g, prof.d2x_g, 0.0), coeffs(prof.dy_g, prof.d2y_g, g)


def upper_edge(biped: Biped, pm: PoincareMap, prof: PathProfile, friction: float = np.inf):
    """Largest pre-impact xi whose next step keeps R_y > 0 (and |R_x| <= mu R_y) [(kg m^2/s)^2].

    ``xi(th3) = delta_ss^2 delta_sigma^2 xi_pre + V`` makes each reaction affine in xi_pre, so the
    edge is a minimum over the step of a ratio. Returns ``(xi_max, reason)``; ``reason`` says which
    constraint binds (``"lift_off"`` or ``"slip"``); ``(inf, "")`` when nothing binds.
    """
    (ax, bx), (ay, by) = ground_reaction_coefficients(prof, biped.total_mass, biped.robot.gravity)
    gain = prof.delta_ss ** 2 * pm.delta_sigma ** 2  # d xi(th3) / d xi_pre
    # constraint: alpha + beta xi_pre > 0
    constraints = [("lift_off", ay + by * prof.V, by * gain)]
    if np.isfinite(friction):
        constraints.append(("slip", friction * (ay + by * prof.V) - (ax + bx * prof.V),
                            (friction * by - bx) * gain))
        constraints.append(("slip", friction * (ay + by * prof.V) + (ax + bx * prof.V),
                            (friction * by + bx) * gain))
    best, reason = np.inf, ""
    for name, alpha, beta in constraints:
        neg = beta < 0
        if np.any(neg):
            bound = float(np.min(alpha[neg] / -beta[neg]))
            if bound < best:
                best, reason = bound, name
    return best, reason


def impact_com_velocities(biped: Biped, path: ReferencePath, xi_pre: float):
    """CoM velocity just before and just after the impact for pre-impact ``xi_pre`` [m/s]."""
    q_f, dq_f = state_on_path(biped, path, path.th3_f, xi_pre)
    imp = biped.impact(q_f, dq_f)
    return biped.com_velocity(q_f, dq_f), biped.com_velocity(imp.q, imp.dq)
