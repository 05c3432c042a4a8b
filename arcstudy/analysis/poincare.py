"""The analytic Poincaré map of the zero dynamics (``docs/model.md`` §5, paper §5).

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
from functools import lru_cache

import numpy as np
from numpy.polynomial import chebyshev as C

from ..control.reference import ReferencePath
from ..model.biped import Biped

#: Number of Chebyshev nodes along the step (spectral accuracy: see
#: tests/test_reference_and_map.py::test_chebyshev_quadrature_has_converged).
DEFAULT_NODES = 48
#: |delta2 - 1| below which a cycle is called neutral (with |V| small relative to its scale).
NEUTRAL_TOL = 1e-9


@lru_cache(maxsize=8)
def spectral_operators(nodes: int, dense: int):
    """Matrices of Chebyshev interpolation at ``nodes`` first-kind points on x in [-1, 1].

    ``x = +1`` is th3_i (where every integral starts) and ``x = -1`` is th3_f. Returns the nodes,
    the values -> coefficients matrix, and values -> antiderivative (zero at x = +1) evaluated at
    the nodes, at x = -1 and at ``dense`` equispaced points.
    """
    x = C.chebpts1(nodes)
    to_coeffs = np.linalg.inv(C.chebvander(x, nodes - 1))
    integ = np.zeros((nodes + 1, nodes))
    for j in range(nodes):
        e = np.zeros(nodes)
        e[j] = 1.0
        integ[:, j] = C.chebint(e, lbnd=1.0)
    antideriv = integ @ to_coeffs
    x_dense = np.linspace(1.0, -1.0, dense)
    return {
        "x": x,
        "to_coeffs": to_coeffs,
        "int_nodes": C.chebvander(x, nodes) @ antideriv,
        "int_end": C.chebvander(np.array([-1.0]), nodes)[0] @ antideriv,
        "int_dense": C.chebvander(x_dense, nodes) @ antideriv,
        "x_dense": x_dense,
    }


@dataclass
class ZeroDynamics:
    """Path quantities of the zero dynamics on [th3_f, th3_i], as Chebyshev interpolants.

    The callables take th3 [rad]; ``G = int_{th3_i}^{th3} K2`` and
    ``W = int_{th3_i}^{th3} K1 exp(-2G)``, so ``delta_ss = exp(G)`` and ``V = exp(2G) W``.
    """

    th3_i: float
    th3_f: float
    values: dict  # node values of K1, K2, I_sigma, G, W

    def _series(self, name):
        cache = self.__dict__.setdefault("_cache", {})
        if name not in cache:
            n = len(self.values[name])
            coeffs = spectral_operators(n, 2)["to_coeffs"] @ self.values[name]
            cache[name] = C.Chebyshev(coeffs, domain=[self.th3_f, self.th3_i])
        return cache[name]

    def K1(self, th3):
        return self._series("K1")(th3)

    def K2(self, th3):
        return self._series("K2")(th3)

    def I_sigma(self, th3):
        """I_sigma(th3) [kg m^2]."""
        return self._series("I_sigma")(th3)

    def G(self, th3):
        return self._series("G")(th3)

    def W(self, th3):
        return self._series("W")(th3)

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
    J = gen.com_jacobian_vec(q, p)
    dy_g = sum(J[5 + k] * dq[k] for k in range(5))
    S = gen.momentum_row_vec(q, p)
    I_sigma = sum(S[k] * dq[k] for k in range(5))
    M, g, R = biped.total_mass, biped.robot.gravity, biped.robot.radius
    K1 = -M * g * (x_g + R * th3) * I_sigma
    K2 = M * R * dy_g / I_sigma
    return {"I_sigma": I_sigma, "x_G": x_g, "y_G": y_g, "dy_G": dy_g, "K1": K1, "K2": K2}


def _solve(biped, path, nodes, dense):
    ops = spectral_operators(nodes, dense)
    half = 0.5 * (path.th3_i - path.th3_f)
    mid = 0.5 * (path.th3_i + path.th3_f)
    th3 = np.concatenate([mid + half * ops["x"], [path.th3_i, path.th3_f]])
    pq = path_quantities(biped, path, th3)
    K1, K2, I_s = pq["K1"][:nodes], pq["K2"][:nodes], pq["I_sigma"]
    G = half * (ops["int_nodes"] @ K2)
    integrand = K1 * np.exp(-2.0 * G)
    W = half * (ops["int_nodes"] @ integrand)
    G_f = half * (ops["int_end"] @ K2)
    W_f = half * (ops["int_end"] @ integrand)
    W_dense = half * (ops["int_dense"] @ integrand)
    zd = ZeroDynamics(path.th3_i, path.th3_f,
                      {"K1": K1, "K2": K2, "I_sigma": I_s[:nodes], "G": G, "W": W})
    return zd, ops, half, mid, G_f, W_f, W_dense, I_s[nodes], I_s[nodes + 1]


def zero_dynamics(biped: Biped, path: ReferencePath, nodes: int = DEFAULT_NODES) -> ZeroDynamics:
    """Chebyshev representation of the zero dynamics over one step."""
    return _solve(biped, path, nodes, 2)[0]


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
    I_sigma_i, I_sigma_f : float
        I_sigma just after and just before impact [kg m^2].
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
    I_sigma_i: float
    I_sigma_f: float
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
                 dense: int = 241) -> PoincareMap:
    """The analytic Poincaré map of one designed gait."""
    zd, ops, half, mid, G_f, W_f, W_dense, I_i, I_f = _solve(biped, path, nodes, dense)
    delta_ss = float(np.exp(G_f))
    delta_sigma = I_i * path.delta_th3 / I_f
    delta2 = delta_ss ** 2 * delta_sigma ** 2
    V = float(np.exp(2.0 * G_f) * W_f)
    v_scale = float(np.max(np.abs(W_dense)))
    case = classify(delta2, V, v_scale)
    xi_min_start, th3_crest = _crest(-W_dense, mid + half * ops["x_dense"])
    xi_c = V / (1.0 - delta2) if case in ("stable", "unstable") else float("nan")
    return PoincareMap(delta_ss, delta_sigma, delta2, V, xi_c, case,
                       xi_min_start / delta_sigma ** 2, xi_min_start, th3_crest, float(I_i),
                       float(I_f), zd)


def _crest(values, th3):
    """Maximum of sampled values, refined by a parabola through the three best samples.

    eq. 45: xi(th3_i) > max(-V / delta_ss^2) = max(-W); -W is zero at th3_i, so the bound is >= 0.
    """
    k = int(np.argmax(values))
    peak, where = float(values[k]), float(th3[k])
    if 0 < k < len(values) - 1:
        y0, y1, y2 = values[k - 1], values[k], values[k + 1]
        curvature = y0 - 2.0 * y1 + y2
        if curvature < 0:
            shift = 0.5 * (y0 - y2) / curvature
            peak = float(y1 - 0.25 * (y0 - y2) * shift)
            where = float(th3[k] + shift * (th3[1] - th3[0]))
    return max(0.0, peak), where
