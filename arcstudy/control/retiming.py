"""The re-timed path: the reference re-designed at each impact from the actual post-impact state.

The designed path (``reference.design_reference``) starts at the post-impact state its own impact
gives: on the cycle the outputs start on it. After a disturbance (a step down, a push, a changed
path parameter) the post-impact stance angle ``th3+`` and the outputs' values and slopes are not
the designed ones, and the fixed path is then evaluated outside the range it was designed for while
the tracking controller fights the error (docs/model.md §4).

The re-timed path is the same polynomial design in the normalised phase

    s = (th3+ - th3) / (th3+ - th3_f),  s in [0, 1] from the actual post-impact th3 to th3_f,

with the five conditions per output of the designed path, re-placed in s: at ``s = 1`` (th3_f) the
designed final values and slopes (so the next impact is the designed one), at the designed path's
phase of its middle condition ``s_m = th3_i / (th3_i - th3_f)`` (th3 = 0 on the designed step) the
middle values, and at ``s = 0`` the *actual* post-impact outputs and slopes ``dh/dth3 = h'/th3'``:
the outputs start on the path, with zero error and zero error rate. A polynomial in s is a
polynomial in th3 of the same degree, so the path is stored (and the compiled kernels read it) as
the monomial coefficients in th3 they already take.

A post-impact state within ``RETIME_TOLERANCE`` of the designed one keeps the designed path itself
(the same object): on the cycle a run is today's run bitwise, and round-off is left to the tracking
controller, which removes it within the step.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .reference import H_Q, ReferencePath, basis, extra_terms, outputs

#: Largest |th3+ - th3_i| [rad], |h+ - h_d(th3+)| [rad, m] and |dh/dth3 - h_d'(th3+)| [rad/rad,
#: m/rad] for which the designed path is kept as it is (round-off of the impact and the
#: integration on the cycle is ~1e-9).
RETIME_TOLERANCE = 1e-7
#: A re-timed step must span at least this fraction of the designed step's th3 range [-]; below it
#: (a post-impact th3 at or behind the middle condition) the designed path is kept.
MIN_SPAN = 0.25


@dataclass(frozen=True)
class StepEnd:
    """What a step's path ends on and passes through: the designed final and middle conditions.

    Attributes
    ----------
    th3_f : float
        Stance-leg angle just before impact [rad].
    h_f, s_f : ndarray (4,)
        Output values and slopes dh/dth3 just before impact [rad, rad, m, m; per rad].
    h_m : ndarray (4,)
        Output values at the middle condition [rad, rad, m, m].
    phase_middle : float
        Normalised phase s_m of the middle condition (th3 = 0 on the designed step) [-].
    extra : ndarray (4, n) or None
        ``gait.extra_coefficients``: the higher-degree terms, re-placed on the re-timed step.
    designed : ReferencePath
        The designed path of the gait these final conditions are from (its impact, delta_th3 and
        th3_i: the impact that ends the step is its).
    own : bool
        Whether ``designed`` itself meets these conditions (False when the middle values were
        replaced): only then is it kept for a state that starts on it.
    """

    th3_f: float
    h_f: np.ndarray
    s_f: np.ndarray
    h_m: np.ndarray
    phase_middle: float
    extra: np.ndarray | None
    designed: ReferencePath
    own: bool = True


def step_end(path: ReferencePath, extra_coefficients=(), h_m=None) -> StepEnd:
    """The final and middle conditions of a designed path (``h_m`` replaces its middle values)."""
    c = path.conditions
    middle = np.asarray(c["h_m"] if h_m is None else h_m, float)
    extra = np.asarray(extra_coefficients, float) if extra_coefficients else None
    return StepEnd(path.th3_f, np.asarray(c["h_f"], float), np.asarray(c["s_f"], float), middle,
                   path.th3_i / (path.th3_i - path.th3_f), extra, path, h_m is None)


def post_impact_outputs(q, dq):
    """(th3, h, dh/dth3) of a state: the stance angle, the outputs and their slopes h'/th3'."""
    q = np.asarray(q, float)
    dq = np.asarray(dq, float)
    return float(q[4]), outputs(q), (H_Q @ dq) / dq[4]


def on_path(path: ReferencePath, th3: float, h, s, tolerance: float = RETIME_TOLERANCE) -> bool:
    """Whether a post-impact state (th3, h, slopes s) is the designed path's start, to ``tolerance``."""
    return (abs(th3 - path.th3_i) <= tolerance and float(np.max(np.abs(h - path.h(th3)))) <= tolerance
            and float(np.max(np.abs(s - path.h(th3, 1)))) <= tolerance)


def retimed_path(end: StepEnd, th3_start: float, h_start, s_start) -> ReferencePath | None:
    """The path from the post-impact (th3_start, outputs h_start, slopes s_start) to ``end``.

    Returns None when the step from ``th3_start`` is too short to re-time (``MIN_SPAN``): the caller
    keeps the designed path.
    """
    th3_f = end.th3_f
    span = th3_start - th3_f
    designed_span = end.designed.th3_i - th3_f
    if not span >= MIN_SPAN * designed_span:
        return None
    th3_m = th3_start - end.phase_middle * span
    lhs = np.vstack([basis(th3_f), basis(th3_f, 1), basis(th3_m), basis(th3_start), basis(th3_start, 1)])
    rhs = np.vstack([end.h_f, end.s_f, end.h_m, np.asarray(h_start, float), np.asarray(s_start, float)])
    coeffs = np.linalg.solve(lhs, rhs).T
    if end.extra is not None:
        # the designed terms vanish at th3 = 0 and, with their slope, at both ends; re-placed, they
        # vanish at the re-timed middle and ends: the same terms as functions of the phase s
        coeffs = np.pad(coeffs, ((0, 0), (0, end.extra.shape[1]))) + end.extra @ _shifted_terms(
            th3_f, th3_start, th3_m, end.extra.shape[1])
    conditions = {"h_f": end.h_f, "s_f": end.s_f, "h_m": end.h_m, "h_i": np.asarray(h_start, float),
                  "s_i": np.asarray(s_start, float), "th3_m": th3_m}
    return replace(end.designed, coeffs=coeffs, th3_i=float(th3_start), initial_slopes=np.asarray(s_start, float),
                   conditions=conditions)


def _shifted_terms(th3_f: float, th3_i: float, th3_m: float, n: int) -> np.ndarray:
    """``reference.extra_terms`` with the bump's middle zero at th3_m instead of 0 (monomials in th3)."""
    P = np.polynomial.Polynomial
    in_u = extra_terms(th3_f - th3_m, th3_i - th3_m, n)  # the terms in u = th3 - th3_m
    shift = P([-th3_m, 1.0])
    out = np.zeros_like(in_u)
    for k in range(n):
        poly = P(in_u[k])(shift)
        out[k, :len(poly.coef)] = poly.coef
    return out


def retime(end: StepEnd, q, dq) -> tuple[ReferencePath, bool]:
    """The path of the step that starts at the post-impact state (q, dq), and whether it is re-timed.

    The designed path of ``end`` is kept when it meets ``end``'s conditions and the state starts on
    it (``on_path``), when the step is too short to re-time, or when the state has no finite slopes
    (th3' = 0).
    """
    th3, h, s = post_impact_outputs(q, dq)
    if not np.all(np.isfinite(s)) or (end.own and on_path(end.designed, th3, h, s)):
        return end.designed, False
    path = retimed_path(end, th3, h, s)
    return (end.designed, False) if path is None else (path, True)
