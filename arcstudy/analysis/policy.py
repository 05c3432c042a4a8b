"""A controlled Markov chain on random ground: the gait of each step chosen from a library.

The chain of ``analysis.markov`` has one gait; here each step may take any gait b of a library, so
the state carries the gait of the step that led to it: s = (a, i, j), gait a's step ending with
pre-impact xi_i on a level h_j. ``meshes[a][b]`` is the one-step map of the full simulation from
the states of gait a with the next step taken by gait b (a ``StepMesh``, its states a's), so
action b moves s to (b, i', m) with the probability that the next height lands "at" node m
(``StepMesh.landing_weights``) shared linearly between the two xi nodes of gait b's column m around
the next xi. What is left of a row falls; the part of it whose fall comes one step later (the next
step survives, the step after falls wherever it lands: ``StepMesh.landing_masses``) goes to a last
state ``doomed`` that falls at its next step, so that walk's falling step is counted as the Monte
Carlo counts it (D440).

The policy maximises the MFPT (expected steps to the fall, the falling step included):

    m(s) = 1 + max_b sum_s' Q_b[s, s'] m(s')          (proprioceptive: b from s alone)
    m(s) = 1 + sum_m max_b sum_s' Q_b[s, m, s'] m(s')  (preview: b also from the next height's node m)

by value iteration started from the fixed gait's own MFPT (the policy that always takes it), so
the iterates never decrease and the policy found is never worse than that gait on the chain; the
policy's MFPT is then evaluated exactly, by the linear system of its own transition matrix.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .markov import StepMesh, interpolation_weights, start_distribution

INFORMATION = ("proprioceptive", "preview")
#: Relative change of the values at which value iteration stops [-].
VALUE_TOLERANCE = 1e-10
#: An MFPT above this is infinite (a set of states the policy never leaves) [steps].
MFPT_INFINITE = 1e12


def doomed_state(T: np.ndarray) -> int:
    """The index of ``action_transitions``' last state, which falls at its next step."""
    return T.shape[1] - 1


def height_intervals(heights: np.ndarray) -> list[tuple[float, float]]:
    """The next heights nearest to each node: (-inf, mid_0), (mid_0, mid_1), ..., (mid_last, inf) [m]."""
    mids = 0.5 * (heights[1:] + heights[:-1])
    bounds = np.concatenate([[-math.inf], mids, [math.inf]])
    return [(float(bounds[k]), float(bounds[k + 1])) for k in range(len(heights))]


def action_transitions(meshes, std: float, distribution: str) -> tuple[np.ndarray, np.ndarray]:
    """The transition tensor T[b, s, k, s']: from state s, the next height in the interval nearest
    to node k (``height_intervals``), by gait b, to state s'.

    Parameters
    ----------
    meshes : list of list of StepMesh
        ``meshes[a][b]``; every mesh has the same height nodes, ``meshes[a][b].xi`` = ``meshes[a][a].xi``.
    std, distribution
        The height distribution (``analysis.markov``).

    Returns
    -------
    T : ndarray (n_gaits, n_states + 1, n_h, n_states + 1)
        States are s = (a * n_xi + i) * n_h + j, and last the doomed state (``doomed_state``),
        whose row is 0. Summed over k it is the chain of each gait.
    valid : ndarray (n_states + 1,) of bool
        Whether each state is reachable (its mesh state was reached; the doomed state is not a
        mesh state: False).
    """
    n = len(meshes)
    n_xi, n_h = meshes[0][0].shape
    size = n * n_xi * n_h
    T = np.zeros((n, size + 1, n_h, size + 1))
    columns = [[meshes[b][b].column(m) for m in range(n_h)] for b in range(n)]
    intervals = height_intervals(meshes[0][0].heights)
    for a in range(n):
        for b in range(n):
            mesh: StepMesh = meshes[a][b]
            for k, (lo, hi) in enumerate(intervals):
                masses, later = mesh.landing_masses(std, distribution, lo, hi)
                for i in range(n_xi):
                    for j in range(n_h):
                        if not math.isfinite(meshes[a][a].xi[i, j]):
                            continue
                        row = (a * n_xi + i) * n_h + j
                        T[b, row, k, size] += later[i, j]
                        for m in range(n_h):
                            index, values = columns[b][m]
                            if masses[i, j, m] <= 0.0 or not len(index):
                                continue
                            for q, w in interpolation_weights(values, float(mesh.next_xi[i, j, m])):
                                T[b, row, k, (b * n_xi + index[q]) * n_h + m] += w * masses[i, j, m]
    valid = np.array([math.isfinite(meshes[a][a].xi[i, j]) for a in range(n) for i in range(n_xi)
                      for j in range(n_h)] + [False])
    return T, valid


def policy_matrix(T: np.ndarray, policy: np.ndarray) -> np.ndarray:
    """Q[s, s'] of a policy: ``policy`` (n_states,) gait per state, or (n_states, n_h) per state and
    next height node (preview)."""
    n, size, n_h, _ = T.shape
    Q = np.zeros((size, size))
    for s in range(size):
        if policy.ndim == 1:
            Q[s] = T[policy[s], s].sum(axis=0)
        else:
            for m in range(n_h):
                Q[s] += T[policy[s, m], s, m]
    return Q


def evaluate(Q: np.ndarray, leak_tolerance: float = 1e-13) -> np.ndarray:
    """Expected steps to the fall from each state, (I - Q) m = 1; inf for the states from which the
    fall cannot be reached (solved on the others, where I - Q is regular)."""
    size = len(Q)
    leak = 1.0 - Q.sum(axis=1)
    falls = leak > leak_tolerance
    reach = falls.copy()  # states with a path of positive probability to a leaking state
    while True:
        more = reach | (Q[:, reach].sum(axis=1) > 0)
        if np.array_equal(more, reach):
            break
        reach = more
    # a state that may enter the states that never fall has an infinite expectation too
    never = ~reach
    while True:
        more = never | (Q[:, never].sum(axis=1) > 0)
        if np.array_equal(more, never):
            break
        never = more
    finite = ~never
    m = np.full(size, math.inf)
    if finite.any():
        sub = Q[np.ix_(finite, finite)]
        try:
            m[finite] = np.linalg.solve(np.eye(int(finite.sum())) - sub, np.ones(int(finite.sum())))
        except np.linalg.LinAlgError:
            return m
    m[~np.isfinite(m) | (m < 0) | (m > MFPT_INFINITE)] = math.inf
    return m


@dataclass
class PolicyResult:
    """The optimal policy of a controlled chain.

    Attributes
    ----------
    policy : ndarray (n_states,) or (n_states, n_h) of int
        The gait chosen in each state (and, with preview, for each next height node).
    values : ndarray (n_states,)
        MFPT from each state under the policy, exactly [steps].
    fixed_values : ndarray (n_states,)
        MFPT from each state when the fixed gait is always taken [steps].
    iterations : int
        Value iterations made.
    """

    policy: np.ndarray
    values: np.ndarray
    fixed_values: np.ndarray
    iterations: int


def value_iteration(T: np.ndarray, fixed: int, information: str = "proprioceptive",
                    max_iterations: int = 2000) -> PolicyResult:
    """The policy maximising the MFPT on the chain (module docstring), from the fixed gait's MFPT."""
    if information not in INFORMATION:
        raise ValueError(f"unknown information {information!r}; expected one of {INFORMATION}")
    n, size, n_h, _ = T.shape
    fixed_policy = np.full(size, fixed, dtype=int)
    fixed_values = evaluate(policy_matrix(T, fixed_policy))
    # a finite cap for the iteration (an infinite MFPT stays infinite through it)
    cap = MFPT_INFINITE
    V = np.minimum(fixed_values, cap)
    iterations = 0
    while iterations < max_iterations:
        iterations += 1
        per_height = np.einsum("bsmt,t->bsm", T, V)  # (n, size, n_h)
        if information == "preview":
            best = per_height.max(axis=0).sum(axis=1)
        else:
            best = per_height.sum(axis=2).max(axis=0)
        V_new = np.minimum(1.0 + best, cap)
        V_new = np.maximum(V_new, V)  # monotone from a feasible policy's value (round-off only)
        change = np.max(np.abs(V_new - V) / np.maximum(V_new, 1.0))
        V = V_new
        if change < VALUE_TOLERANCE:
            break
    # the greedy policy of the values, then policy iteration from it until it is stable (value
    # iteration converges like lambda2^k, slowly when the MFPT is long; each round here is exact)
    policy = _greedy(T, V, fixed, information)
    values = evaluate(policy_matrix(T, policy))
    for _ in range(50):
        better = _greedy(T, np.minimum(values, cap), policy, information)
        if np.array_equal(better, policy):
            break
        policy, values = better, evaluate(policy_matrix(T, better))
    return PolicyResult(policy, values, fixed_values, iterations)


def _greedy(T: np.ndarray, V: np.ndarray, keep, information: str) -> np.ndarray:
    """The policy greedy in V; ``keep`` (a gait, or the current policy) wherever it is as good."""
    per_height = np.einsum("bsmt,t->bsm", T, V)
    scores = per_height if information == "preview" else per_height.sum(axis=2)
    best = scores.max(axis=0)
    choice = scores.argmax(axis=0)
    size = T.shape[1]
    current = np.broadcast_to(np.asarray(keep), choice.shape) if np.ndim(keep) else np.full(choice.shape, keep)
    current_score = np.take_along_axis(scores, current[None].astype(int), axis=0)[0]
    stay = current_score >= best - 1e-9 * np.maximum(np.abs(best), 1.0)
    del size
    return np.where(stay, current, choice).astype(int)


def start_weights(meshes, gait: int, xi0: float) -> np.ndarray:
    """The start state (gait ``gait`` at pre-impact xi0 on level ground) as weights on the states
    of ``action_transitions`` (the doomed state last)."""
    n = len(meshes)
    n_xi, n_h = meshes[0][0].shape
    pi0 = np.zeros(n * n_xi * n_h + 1)
    pi0[gait * n_xi * n_h:(gait + 1) * n_xi * n_h] = start_distribution(meshes[gait][gait], xi0)
    return pi0


def nearest_state(mesh: StepMesh, gait: int, xi: float, h: float) -> int:
    """The state index of gait ``gait`` whose node is nearest to (xi, h) (its column's nearest xi)."""
    n_xi, n_h = mesh.shape
    j = int(np.argmin(np.abs(mesh.heights - h)))
    index, values = mesh.column(j)
    if not len(index):
        return -1
    i = int(index[int(np.argmin(np.abs(values - xi)))])
    return (gait * n_xi + i) * n_h + j
