"""Floquet multipliers of the full-order closed loop: the Jacobian of the step-to-step map.

The map is taken from the state just after one impact (10 numbers, step frame) to the state just
after the next. Its Jacobian at the cycle comes from central differences with a relative step
``eps`` per coordinate. One multiplier belongs to the zero dynamics and should equal the analytic
map's delta2; the paper argues the others are set by the gains and are near zero.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..sim.hybrid import Simulator


class FloquetError(RuntimeError):
    """A perturbed step did not complete, so the map has no Jacobian there."""


def step_map(sim: Simulator, x):
    """Post-impact state -> next post-impact state (one full step and impact)."""
    outcome, message, x_pre, _ = sim.step(x)
    if outcome != "touchdown":
        raise FloquetError(f"perturbed step ended with {outcome}: {message}")
    imp = sim.biped.impact(x_pre[:5], x_pre[5:], friction=sim.friction)
    return np.concatenate([imp.q, imp.dq])


@dataclass
class FloquetResult:
    jacobian: np.ndarray
    multipliers: np.ndarray  # sorted by decreasing modulus
    zero_dynamics_index: int
    fixed_point_residual: float
    eps: float


def floquet_multipliers(sim: Simulator, x_star, delta2_hint: float, eps: float = 1e-6) -> FloquetResult:
    """Eigenvalues of the step map's Jacobian at ``x_star`` (a post-impact state on the cycle).

    Parameters
    ----------
    delta2_hint : float
        The analytic map's slope; the multiplier closest to it is labelled the zero-dynamics one.
    eps : float
        Central-difference step, relative to max(|x_j|, 1).
    """
    x_star = np.asarray(x_star, float)
    residual = float(np.max(np.abs(step_map(sim, x_star) - x_star)))
    J = np.zeros((10, 10))
    for j in range(10):
        h = eps * max(abs(x_star[j]), 1.0)
        e = np.zeros(10)
        e[j] = h
        J[:, j] = (step_map(sim, x_star + e) - step_map(sim, x_star - e)) / (2.0 * h)
    lam = np.linalg.eigvals(J)
    lam = lam[np.argsort(-np.abs(lam))]
    k = int(np.argmin(np.abs(lam - delta2_hint)))
    return FloquetResult(J, lam, k, residual, eps)
