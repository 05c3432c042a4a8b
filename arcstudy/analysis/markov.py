"""A Markov chain of the step-to-step map on random ground, with the fall as its absorbing state.

The reduced state is the pre-impact pair (xi, h): the zero-dynamics energy just before touchdown
and the height of the ground the swing foot lands on (relative to the stance foot's). Both are
needed: at the same xi, the impact after a step down loses more (the legs are spread wider), so
the next step starts slower. The rest of the state is on the path at touchdown because the
tracking errors the impact causes die out within the step.

A mesh holds, for every state (xi_i, h_j) and every next height g_m of a fixed grid, the next
pre-impact xi after one step of the full simulation landing on g_m (or NaN for a fall), the
bisected fall boundaries between nodes that survive and nodes that fall, and the windows of next
heights, found by a finer scan, where the step after starts outside its admissible set (a
window may lie between two surviving nodes: a drop of 1.5 cm lifts the stance foot off at once
where 1 and 2 cm do not). The probability of the
next height is shared between the surviving nodes linearly in g (hat functions: a height between
two nodes is interpolated, not rounded to one, which matters because the fall risk of the step
after grows steeply with the height just landed on), less the heights in the windows; a node's
share goes to the state
(xi'(g_m), g_m), spread linearly between the two xi nodes of that column around xi'. What is
left falls: in the next step, or, for the heights whose next step survives but dooms the step
after (it falls wherever it lands: a mesh node named ``*_next``, a window), in the step after,
through one more state that falls at its next step (``landing_masses``; the walk takes that
step, and Monte Carlo counts it, D440). Then

- ``mfpt = (I - Q)^-1 1`` at the starting state: the expected number of steps until the fall, the
  falling step included (the MFPT of Byl & Tedrake's metastable walkers);
- ``lambda2`` = the spectral radius of Q, the per-step survival of the quasi-stationary
  distribution, so MFPT ~ 1 / (1 - lambda2) after the first steps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.stats import norm

DISTRIBUTIONS = ("normal", "uniform")
#: A mesh failure named ``<fall>_next``: the step onto that height survives, the step after falls
#: wherever it lands (``terrain.mesh.DOOMED``).
DOOMED_SUFFIX = "_next"


def height_cdf(x: np.ndarray, std: float, distribution: str) -> np.ndarray:
    """CDF of a step height of zero mean and standard deviation ``std`` [m] at heights ``x`` [m].

    ``uniform`` is uniform on [-sqrt(3) std, sqrt(3) std]. A zero ``std`` is a step at 0.
    """
    x = np.asarray(x, float)
    if std == 0.0:
        return (x >= 0.0).astype(float)
    if distribution == "normal":
        return norm.cdf(x / std)
    if distribution == "uniform":
        half = math.sqrt(3.0) * std
        return np.clip((x + half) / (2.0 * half), 0.0, 1.0)
    raise ValueError(f"unknown height distribution {distribution!r}; expected one of {DISTRIBUTIONS}")


@dataclass
class StepMesh:
    """The one-step map of the full simulation on a mesh of (xi, h) states and next heights.

    Attributes
    ----------
    xi : ndarray (n_xi, n_h)
        Pre-impact xi of each state [(kg m^2/s)^2], increasing along each height column (each column
        has its own nodes); NaN for a state that cannot be reached (its row falls).
    heights : ndarray (n_h,)
        Height nodes, increasing [m]: the landing heights of the states and of the next step.
    next_xi : ndarray (n_xi, n_h, n_h)
        Pre-impact xi after one step from state (i, j) landing on ``heights[m]``; NaN for a fall.
    edges : ndarray (n_xi, n_h, n_h + 1)
        edges[i, j, m], 0 < m < n_h: the fall boundary between nodes m - 1 and m where one survives
        and the other falls (else their midpoint, unused); edges[i, j, 0] and edges[i, j, n_h]: the
        fall boundaries beyond the end nodes (+-inf when none was found up to the search limit) [m].
    failure : ndarray (n_xi, n_h, n_h) of str
        "ok" or the named fall of each one-step simulation.
    pushes : dict
        push_std [N s] -> (meshes, weights): the same map with a push at each meshed step's start, at
        the push's quadrature nodes (``analyse_chain_mixture``); empty without pushes.
    windows : ndarray (n_xi, n_h, n_w, 2), optional
        windows[i, j, k] = (a, b): next heights a < h < b from state (i, j) that fall although the
        node logic above lets them survive (the step after starts outside its admissible set),
        increasing and disjoint, NaN-padded [m]; None: none.
    """

    xi: np.ndarray
    heights: np.ndarray
    next_xi: np.ndarray
    edges: np.ndarray
    failure: np.ndarray
    pushes: dict = field(default_factory=dict)
    windows: np.ndarray | None = None

    @property
    def shape(self) -> tuple[int, int]:
        return self.xi.shape

    def column(self, m: int) -> tuple[np.ndarray, np.ndarray]:
        """(state indices i, their xi) of height column m, valid ones only, increasing in xi."""
        values = self.xi[:, m]
        index = np.nonzero(np.isfinite(values))[0]
        order = np.argsort(values[index])
        return index[order], values[index][order]

    def falling_windows(self, i: int, j: int) -> np.ndarray:
        """(k, 2) the windows of next heights that fall from state (i, j) (``windows``) [m]."""
        if self.windows is None:
            return np.empty((0, 2))
        w = self.windows[i, j]
        return w[np.isfinite(w[:, 0])]

    def doomed_nodes(self) -> np.ndarray:
        """(n_xi, n_h, n_h) bool: the next heights whose step survives but whose step after falls
        wherever it lands (the mesh's ``*_next`` failures: it rocks back, lifts off or slips)."""
        return np.char.endswith(np.asarray(self.failure, dtype=str), DOOMED_SUFFIX)

    def landing_weights(self, std: float, distribution: str, lo: float = -math.inf,
                        hi: float = math.inf) -> np.ndarray:
        """(n_xi, n_h, n_h) probability that state (i, j) survives its next step and lands "at" node m.

        A next height g between two surviving nodes is shared between them linearly (the hat
        functions of the height grid), so the next state's height is interpolated, not rounded;
        between a surviving and a falling node, the heights up to the bisected boundary go to the
        surviving one, and so do the heights beyond a surviving end node up to its boundary. The
        heights in the state's falling windows fall. ``lo``, ``hi``: only the next heights in
        [lo, hi] count [m].
        """
        return self.landing_masses(std, distribution, lo, hi)[0]

    def landing_masses(self, std: float, distribution: str, lo: float = -math.inf,
                       hi: float = math.inf) -> tuple[np.ndarray, np.ndarray]:
        """``landing_weights`` and (n_xi, n_h) the probability that state (i, j)'s next step
        survives but the step after it falls wherever it lands: a doomed node's share of its cells
        (``doomed_nodes``: up to the bisected boundary beside a surviving node, half the cell
        beside another falling one) and the falling windows' heights (the step after starts
        outside its admissible set). That fall happens one step later than the rest of what the
        weights leave (D440). The falls beyond a surviving end node's boundary count as falls of
        the next step itself (the height grid ends where a single step from the cycle falls)."""
        n_xi, n_h = self.shape
        G = self.heights
        weights = np.zeros((n_xi, n_h, n_h))
        later = np.zeros((n_xi, n_h))
        alive = np.isfinite(self.next_xi)
        doomed = self.doomed_nodes()

        def mass(a, b, falls):
            # (P, E[h; .]) of the heights in [a, b] and [lo, hi] outside the falling windows
            total, first = 0.0, 0.0
            for u, v in surviving_pieces(max(a, lo), min(b, hi), falls):
                p, e = height_moments(u, v, std, distribution)
                total, first = total + p, first + e
            return total, first

        def plain(a, b):
            return height_probability(max(a, lo), min(b, hi), std, distribution)

        def survive(a, b, falls):
            # (P, E[h]) of the surviving heights in [a, b], and the falling windows' share of [a, b]
            p, first = mass(a, b, falls)
            cut = any(u < min(b, hi) and v > max(a, lo) for u, v in falls)
            return p, first, (plain(a, b) - p if cut else 0.0)

        for i in range(n_xi):
            for j in range(n_h):
                e, ok, w, dm = self.edges[i, j], alive[i, j], weights[i, j], doomed[i, j]
                falls = self.falling_windows(i, j)
                late = 0.0
                if ok[0]:
                    p, _, windows = survive(e[0], G[0], falls)
                    w[0] += p
                    late += windows
                elif dm[0]:
                    late += plain(-math.inf, G[0])
                if ok[-1]:
                    p, _, windows = survive(G[-1], e[-1], falls)
                    w[-1] += p
                    late += windows
                elif dm[-1]:
                    late += plain(G[-1], math.inf)
                for m in range(n_h - 1):
                    if ok[m] and ok[m + 1]:
                        p, first, windows = survive(G[m], G[m + 1], falls)
                        width = G[m + 1] - G[m]
                        w[m] += (G[m + 1] * p - first) / width
                        w[m + 1] += (first - G[m] * p) / width
                    elif ok[m]:
                        p, _, windows = survive(G[m], e[m + 1], falls)
                        w[m] += p
                        windows += plain(e[m + 1], G[m + 1]) if dm[m + 1] else 0.0
                    elif ok[m + 1]:
                        p, _, windows = survive(e[m + 1], G[m + 1], falls)
                        w[m + 1] += p
                        windows += plain(G[m], e[m + 1]) if dm[m] else 0.0
                    else:
                        middle = 0.5 * (G[m] + G[m + 1])
                        windows = (plain(G[m], middle) if dm[m] else 0.0) + (plain(middle, G[m + 1]) if dm[m + 1] else 0.0)
                    late += windows
                later[i, j] = late
        weights = np.clip(weights, 0.0, 1.0)
        return weights, np.clip(later, 0.0, np.maximum(1.0 - weights.sum(axis=2), 0.0))


def surviving_pieces(a: float, b: float, falls: np.ndarray) -> list[tuple[float, float]]:
    """The parts of [a, b] outside the increasing, disjoint intervals ``falls`` (k, 2)."""
    pieces, start = [], a
    for u, v in falls:
        if v <= start or u >= b:
            continue
        if u > start:
            pieces.append((start, float(u)))
        start = max(start, float(v))
        if start >= b:
            break
    if start < b:
        pieces.append((start, b))
    return pieces


def height_probability(a: float, b: float, std: float, distribution: str) -> float:
    """P(a < h < b) for a step height of zero mean and deviation ``std`` [m] (``height_moments``'
    first answer, by ``math.erfc`` for the normal: the same to round-off, a tenth of the cost)."""
    if not b > a:
        return 0.0
    if distribution != "normal" or std == 0.0:
        return height_moments(a, b, std, distribution)[0]
    scale = 1.0 / (std * math.sqrt(2.0))
    if b <= 0.0:  # both in the lower half: the upper tail of -h, without cancellation near 1
        return 0.5 * (math.erfc(-b * scale) - math.erfc(-a * scale))
    return 0.5 * (math.erfc(a * scale) - math.erfc(b * scale))


def height_moments(a: float, b: float, std: float, distribution: str) -> tuple[float, float]:
    """(P(a < h < b), E[h; a < h < b]) for a step height of zero mean and deviation ``std`` [m]."""
    if not b > a:
        return 0.0, 0.0
    if std == 0.0:
        return (1.0, 0.0) if a < 0.0 <= b else (0.0, 0.0)
    if distribution == "normal":
        za, zb = a / std, b / std
        mass = float(norm.cdf(zb) - norm.cdf(za)) if zb <= 0 else float(norm.sf(za) - norm.sf(zb))
        return mass, float(std * (norm.pdf(za) - norm.pdf(zb)))
    if distribution == "uniform":
        half = math.sqrt(3.0) * std
        lo, hi = max(a, -half), min(b, half)
        if hi <= lo:
            return 0.0, 0.0
        return (hi - lo) / (2.0 * half), (hi * hi - lo * lo) / (4.0 * half)
    raise ValueError(f"unknown height distribution {distribution!r}; expected one of {DISTRIBUTIONS}")


def interpolation_weights(grid: np.ndarray, x: float) -> list[tuple[int, float]]:
    """Linear weights of ``x`` on the increasing ``grid`` (clamped at the ends)."""
    n = len(grid)
    if n == 1 or x <= grid[0]:
        return [(0, 1.0)]
    if x >= grid[-1]:
        return [(n - 1, 1.0)]
    k = int(np.searchsorted(grid, x)) - 1
    w = (x - grid[k]) / (grid[k + 1] - grid[k])
    return [(k, 1.0 - w), (k + 1, w)]


@dataclass(frozen=True)
class ChainResult:
    """What the chain says about one height distribution.

    Attributes
    ----------
    mfpt : float
        Expected steps until the fall from the start state, the falling step included [steps];
        ``inf`` when no state can fall.
    lambda2 : float
        Largest eigenvalue of the transient block Q (per-step survival at quasi-stationarity) [-].
    survival : ndarray
        P(no fall in the first k steps), k = 0..horizon [-].
    fall_per_step : float
        Fall probability per step of the start state [-].
    """

    mfpt: float
    lambda2: float
    survival: np.ndarray
    fall_per_step: float


def transition_parts(mesh: StepMesh, std: float, distribution: str) -> tuple[np.ndarray, np.ndarray]:
    """Q[s, s'] between transient states s = i * n_h + j (the fall is what each row lacks of 1) and,
    per state s, the part of its fall that happens one step later (``StepMesh.landing_masses``: the
    next step survives, the step after falls wherever it lands)."""
    n_xi, n_h = mesh.shape
    masses, later = mesh.landing_masses(std, distribution)
    columns = [mesh.column(m) for m in range(n_h)]
    Q = np.zeros((n_xi * n_h, n_xi * n_h))
    late = np.zeros(n_xi * n_h)
    for i in range(n_xi):
        for j in range(n_h):
            if not math.isfinite(mesh.xi[i, j]):
                continue
            row = i * n_h + j
            late[row] = later[i, j]
            for m in range(n_h):
                index, values = columns[m]
                if masses[i, j, m] <= 0.0 or not len(index):
                    continue
                for k, w in interpolation_weights(values, float(mesh.next_xi[i, j, m])):
                    Q[row, index[k] * n_h + m] += w * masses[i, j, m]
    return Q, late


def start_distribution(mesh: StepMesh, xi0: float, h0: float = 0.0) -> np.ndarray:
    """The state (xi0, h0) as weights on the mesh nodes (bilinear)."""
    n_xi, n_h = mesh.shape
    pi0 = np.zeros(n_xi * n_h)
    for j, wj in interpolation_weights(mesh.heights, h0):
        index, values = mesh.column(j)
        if not len(index):
            continue
        for k, wi in interpolation_weights(values, xi0):
            pi0[index[k] * n_h + j] += wi * wj
    return pi0


def analyse_chain(mesh: StepMesh, std: float, distribution: str, xi0: float, horizon: int) -> ChainResult:
    """MFPT, lambda2 and the survival curve of the chain for one height distribution.

    Parameters
    ----------
    mesh : StepMesh
    std : float
        Standard deviation of the step heights [m].
    distribution : {"normal", "uniform"}
    xi0 : float
        Pre-impact xi of the start (the cycle's xi_c) [(kg m^2/s)^2]; the start lands at h = 0.
    horizon : int
        Last step of the survival curve.
    """
    Q, later = transition_parts(mesh, std, distribution)
    return chain_result(Q, start_distribution(mesh, xi0), horizon, later)


def analyse_chain_mixture(meshes, weights, std: float, distribution: str, xi0: float, horizon: int) -> ChainResult:
    """``analyse_chain`` for a step map that also depends on a random disturbance drawn per step
    (a push): ``meshes[k]`` is the map at the disturbance's quadrature node k, ``weights[k]`` its
    weight (summing to 1), all on the same states (the same xi nodes), so the transition is the
    weighted sum of the nodes' transitions."""
    parts = [transition_parts(mesh, std, distribution) for mesh in meshes]
    Q = sum(w * part[0] for part, w in zip(parts, weights))
    later = sum(w * part[1] for part, w in zip(parts, weights))
    return chain_result(Q, start_distribution(meshes[0], xi0), horizon, later)


def chain_result(Q: np.ndarray, pi0: np.ndarray, horizon: int, later: np.ndarray | None = None) -> ChainResult:
    """MFPT, lambda2, survival curve and first-step fall probability of the transient block Q from pi0.

    ``later`` (per state, optional): the part of each row's fall that happens one step later, in
    the step after the next (``transition_parts``). Those walks take one more step, the falling
    one, so they pass through a state that falls with certainty at its next step: Q gains that
    state (row 0, column ``later``) for the MFPT and the survival curve (its eigenvalue is 0, so
    lambda2 is Q's). ``fall_per_step`` is what the start's row lacks of 1 in Q, the later falls
    included (the probability that its next landing ends the walk).
    """
    leak = 1.0 - Q.sum(axis=1)
    fall_per_step = float(pi0 @ leak)
    lambda2 = float(np.max(np.abs(np.linalg.eigvals(Q)))) if Q.size else 0.0
    if later is not None and np.any(later > 0.0):
        n = len(Q)
        Q = np.block([[Q, np.asarray(later, float)[:, None]], [np.zeros((1, n + 1))]])
        pi0 = np.append(pi0, 0.0)
        leak = 1.0 - Q.sum(axis=1)
    if np.all(leak <= 1e-15):
        mfpt = math.inf
    else:
        # (I - Q) is singular only when some states can never fall: then the MFPT is infinite.
        try:
            steps = np.linalg.solve(np.eye(len(Q)) - Q, np.ones(len(Q)))
            mfpt = float(pi0 @ steps)
            if not math.isfinite(mfpt) or mfpt < 0 or mfpt > 1e12:
                mfpt = math.inf
        except np.linalg.LinAlgError:
            mfpt = math.inf
    survival = np.empty(horizon + 1)
    dist = pi0.copy()
    for k in range(horizon + 1):
        survival[k] = dist.sum()
        dist = dist @ Q
    return ChainResult(mfpt, lambda2, survival, fall_per_step)
