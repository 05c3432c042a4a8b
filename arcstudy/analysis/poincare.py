"""The analytic Poincaré map of the zero dynamics (``MODEL.md`` §4, paper §5).

On the constraint surface h = h_d(th3) the robot is a one-DoF "virtual pendulum". With the angular
momentum about the moving contact point, ``sigma = I_sigma(th3) th3'``, and ``xi = sigma^2 / 2``:

    dxi/dth3 = K1(th3) + 2 K2(th3) xi,
    K1 = -M g (x_G + R th3) I_sigma,     K2 = M R (dy_G/dth3) / I_sigma,

a linear ODE in xi, solved in closed form over a step starting at th3_i:

    xi(th3) = delta_ss(th3)^2 xi(th3_i) + V(th3),
    delta_ss(th3) = exp(int_{th3_i}^{th3} K2),
    V(th3) = delta_ss(th3)^2 int_{th3_i}^{th3} K1(t) / delta_ss(t)^2 dt.

The integrals are evaluated spectrally: K1 and K2 are sampled at Chebyshev points on
[th3_f, th3_i], interpolated, and integrated exactly as Chebyshev series (the functions are smooth,
so the error decays exponentially with the number of nodes; 48 nodes reach round-off here).

Across the impact ``xi+ = delta_sigma^2 xi-`` with ``delta_sigma = I_sigma(th3_i) delta_th3 / I_sigma(th3_f)``,
so, just before impact, ``xi_{k+1} = delta2 xi_k + V(th3_f)`` with ``delta2 = delta_ss(th3_f)^2 delta_sigma^2``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.polynomial import chebyshev as C

from ..control.reference import ReferencePath
from ..model.biped import Biped

#: Number of Chebyshev nodes along the step (spectral accuracy: see tests/test_poincare.py).
DEFAULT_NODES = 48
#: |delta2 - 1| below which a cycle is called neutral (with |V| small relative to its scale).
NEUTRAL_TOL = 1e-9


@dataclass
class ZeroDynamics:
    """Path quantities of the zero dynamics as Chebyshev series on [th3_f, th3_i]."""

    th3_i: float
    th3_f: float
    K1: C.Chebyshev
    K2: C.Chebyshev
    I_sigma: C.Chebyshev
    G: C.Chebyshev  # int_{th3_i}^{th3} K2
    W: C.Chebyshev  # int_{th3_i}^{th3} K1 exp(-2G)

    def delta_ss(self, th3):
        """delta_ss(th3) [-]."""
        return np.exp(self.G(th3))

    def V(self, th3):
        """Pseudo-potential V(th3) [(kg m^2/s)^2]."""
        return np.exp(2.0 * self.G(th3)) * self.W(th3)

    def xi(self, th3, xi_start):
        """xi(th3) for a step that starts (just after impact) with xi(th3_i) = xi_start."""
        return self.delta_ss(th3) ** 2 * xi_start + self.V(th3)


def path_quantities(biped: Biped, path: ReferencePath, th3):
    """I_sigma, x_G, y_G, dy_G/dth3, K1, K2 along the path at the angles ``th3`` (array)."""
    th3 = np.asarray(th3, float)
    q = path.q(th3)
    dq = path.dq_dth3(th3)
    gen, p = biped.gen, biped.p
    x_g, y_g = gen.com_vec(q, p)
    J = np.array(gen.com_jacobian_vec(q, p)).reshape(2, 5, -1)
    dy_g = np.einsum("jn,jn->n", J[1], dq)
    S = np.array(gen.momentum_row_vec(q, p))
    I_sigma = np.einsum("jn,jn->n", S, dq)
    M, g, R = biped.total_mass, biped.robot.gravity, biped.robot.radius
    K1 = -M * g * (x_g + R * th3) * I_sigma
    K2 = M * R * dy_g / I_sigma
    return {"I_sigma": I_sigma, "x_G": x_g, "y_G": y_g, "dy_G": dy_g, "K1": K1, "K2": K2}


def zero_dynamics(biped: Biped, path: ReferencePath, nodes: int = DEFAULT_NODES) -> ZeroDynamics:
    """Chebyshev representation of the zero dynamics over one step."""
    domain = [path.th3_f, path.th3_i]
    x = C.chebpts1(nodes)
    th3 = 0.5 * (path.th3_i + path.th3_f) + 0.5 * (path.th3_i - path.th3_f) * x
    pq = path_quantities(biped, path, th3)

    def series(values):
        return C.Chebyshev(C.chebfit(x, values, nodes - 1), domain=domain)

    K1, K2, I_sigma = series(pq["K1"]), series(pq["K2"]), series(pq["I_sigma"])
    G = K2.integ(lbnd=path.th3_i)
    W = series(pq["K1"] * np.exp(-2.0 * G(th3))).integ(lbnd=path.th3_i)
    return ZeroDynamics(path.th3_i, path.th3_f, K1, K2, I_sigma, G, W)


@dataclass
class PoincareMap:
    """The step-to-step map xi_{k+1} = delta2 xi_k + V, taken just before impact.

    Attributes
    ----------
    delta_ss : float
        delta_ss(th3_f) [-].
    delta_sigma : float
        Angular-momentum ratio across the impact [-].
    delta2 : float
        Slope of the map [-].
    V : float
        V(th3_f) [(kg m^2/s)^2].
    xi_c : float
        Fixed point V / (1 - delta2), NaN when no cycle exists [(kg m^2/s)^2].
    case : str
        ``"stable"``, ``"neutral"``, ``"unstable"`` or ``"no_cycle"``.
    xi_min : float
        Lower edge of the basin, as a pre-impact xi: below it the next step is not completed [(kg m^2/s)^2].
    xi_min_start : float
        The same edge as xi just after impact, max over the step of -V/delta_ss^2 (eq. 45).
    th3_crest : float
        Where -V/delta_ss^2 peaks: the crest a step started at xi_min_start just reaches [rad].
    """

    delta_ss: float
    delta_sigma: float
    delta2: float
    V: float
    xi_c: float
    case: str
    xi_min: float
    xi_min_start: float
    th3_crest: float
    zd: ZeroDynamics

    def step(self, xi):
        """xi just before the next impact from xi just before this one (no basin check)."""
        return self.delta2 * np.asarray(xi, float) + self.V

    def completes_step(self, xi):
        """Whether the step after a pre-impact xi is completed (xi stays positive)."""
        return np.asarray(xi, float) > self.xi_min


def classify(delta2: float, V: float, v_scale: float = 1.0) -> str:
    """Case of the fixed point (paper §5.5)."""
    if abs(delta2 - 1.0) <= NEUTRAL_TOL and abs(V) <= NEUTRAL_TOL * max(v_scale, 1.0):
        return "neutral"
    if delta2 < 1.0 and V > 0.0:
        return "stable"
    if delta2 > 1.0 and V < 0.0:
        return "unstable"
    return "no_cycle"


def poincare_map(biped: Biped, path: ReferencePath, nodes: int = DEFAULT_NODES,
                 dense: int = 801) -> PoincareMap:
    """The analytic Poincaré map of one designed gait."""
    zd = zero_dynamics(biped, path, nodes)
    th3_f, th3_i = path.th3_f, path.th3_i
    delta_ss = float(zd.delta_ss(th3_f))
    I_i, I_f = float(zd.I_sigma(th3_i)), float(zd.I_sigma(th3_f))
    delta_sigma = I_i * path.delta_th3 / I_f
    delta2 = delta_ss ** 2 * delta_sigma ** 2
    V = float(zd.V(th3_f))
    v_scale = float(np.max(np.abs(zd.V(np.linspace(th3_f, th3_i, 33)))))
    case = classify(delta2, V, v_scale)
    xi_c = V / (1.0 - delta2) if case in ("stable", "unstable") else float("nan")

    # eq. 45: xi(th3_i) > max(-V / delta_ss^2) = max(-W); refine the dense maximum at W' = 0
    grid = np.linspace(th3_f, th3_i, dense)
    crit = zd.W.deriv().roots()
    crit = crit[np.isreal(crit)].real
    crit = crit[(crit >= th3_f) & (crit <= th3_i)]
    cand = np.concatenate([grid, crit])
    minus_w = -zd.W(cand)
    k = int(np.argmax(minus_w))
    xi_min_start = max(0.0, float(minus_w[k]))
    return PoincareMap(delta_ss, delta_sigma, delta2, V, xi_c, case,
                       xi_min_start / delta_sigma ** 2, xi_min_start, float(cand[k]), zd)
