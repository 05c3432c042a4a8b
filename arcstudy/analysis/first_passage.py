"""Mean first passage time (steps to a fall) from runs that may be cut off before they fall.

Each step of a walk on random ground is a trial that ends the walk with some probability p; the
number of steps taken, the falling one included, is then geometric with mean ``1/p``. A run that
reaches ``max_steps`` without falling is *censored*: it says the walk lasts at least that long. The
likelihood of ``falls`` falls over ``completed`` completed steps (every run's steps without a fall,
censored or not) is ``p^falls (1 - p)^completed``, whose maximum is ``p = falls / (falls +
completed)``; the 95 % interval is the profile-likelihood (likelihood-ratio) one, which stays valid
with no fall at all (then only a lower bound on the MFPT exists).

Example
-------
>>> estimate = geometric_mfpt(falls=40, completed=3960)
>>> round(estimate.mfpt), round(estimate.low), round(estimate.high)
(100, 75, 138)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq
from scipy.stats import chi2

#: Half the 95 % quantile of chi^2 with one degree of freedom: the likelihood-ratio cut.
LR_CUT_95 = 0.5 * float(chi2.ppf(0.95, 1))


@dataclass(frozen=True)
class MfptEstimate:
    """MLE and 95 % profile-likelihood interval of the mean number of steps to a fall.

    Attributes
    ----------
    mfpt, low, high : float
        Expected steps until the fall, the falling step included (``1/p``) [steps]; ``inf`` when
        no run fell (``high`` is ``inf`` then too).
    p, p_low, p_high : float
        Probability of a fall per step and its interval [-].
    falls, completed : int
        Falls observed, and steps completed without a fall over all runs.
    """

    mfpt: float
    low: float
    high: float
    p: float
    p_low: float
    p_high: float
    falls: int
    completed: int


def _loglik(p: float, falls: int, completed: int) -> float:
    out = 0.0
    if falls:
        out += falls * math.log(p)
    if completed:
        out += completed * math.log1p(-p)
    return out


def geometric_mfpt(falls: int, completed: int, cut: float = LR_CUT_95) -> MfptEstimate:
    """MFPT of a geometric first passage, censoring included, with its likelihood-ratio interval.

    Parameters
    ----------
    falls : int
        Runs that fell.
    completed : int
        Steps completed without a fall, summed over all runs (a censored run adds all its steps).
    cut : float
        Drop of the log-likelihood that bounds the interval (``LR_CUT_95`` for 95 %).

    Returns
    -------
    MfptEstimate
    """
    if falls < 0 or completed < 0:
        raise ValueError(f"falls and completed must be >= 0, got {falls}, {completed}")
    if falls + completed == 0:
        raise ValueError("no step was taken: nothing to estimate")
    p_hat = falls / (falls + completed)
    top = _loglik(p_hat, falls, completed) if 0.0 < p_hat < 1.0 else 0.0

    def gap(p):
        return _loglik(p, falls, completed) - (top - cut)

    tiny = 1e-300
    p_low = 0.0 if falls == 0 else brentq(gap, tiny, p_hat, xtol=1e-15, rtol=1e-12)
    p_high = 1.0 if completed == 0 else brentq(gap, p_hat if p_hat > 0 else tiny, 1.0 - 1e-15,
                                               xtol=1e-15, rtol=1e-12)

    def steps(p):
        return math.inf if p <= 0.0 else 1.0 / p

    return MfptEstimate(steps(p_hat), steps(p_high), steps(p_low), p_hat, p_low, p_high, falls, completed)


def survival_curve(steps: np.ndarray, fell: np.ndarray, horizon: int) -> np.ndarray:
    """Kaplan-Meier estimate of P(no fall in the first k steps), k = 0..horizon.

    Parameters
    ----------
    steps : array of int
        Steps each run completed without a fall.
    fell : array of bool
        Whether the run ended in a fall (else it was censored after ``steps`` steps).
    horizon : int
        Last k.

    Returns
    -------
    ndarray (horizon + 1,)
        ``S[k]``: a run that fell during step k (0-based) has completed k steps and counts as a
        fall at k + 1; a censored run leaves the risk set after its last completed step.
    """
    steps = np.asarray(steps, int)
    fell = np.asarray(fell, bool)
    survival = np.ones(horizon + 1)
    alive = 1.0
    for k in range(1, horizon + 1):
        at_risk = int(np.sum(steps >= k - 1) - np.sum((steps == k - 1) & ~fell))
        deaths = int(np.sum(fell & (steps == k - 1)))
        if at_risk > 0:
            alive *= 1.0 - deaths / at_risk
        survival[k] = alive
    return survival
