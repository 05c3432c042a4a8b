"""The impact's rule: which contact modes are tried, in what order, when a mode fits, and what the
outcome is called (``docs/model.md`` §3).

One rule for the three routes that solve an impact: ``Biped.impact`` (Python, the analytic map's),
the stability study's batch (``studies.stability.batch``, numpy over a batch of points) and the
fast engine's compiled impact, where numba compiles these same function objects
(``njit(cache=True)(mode_consistent)``). So the functions here are plain Python on scalars, and
those the batch calls on arrays (``mode_consistent``, ``mode_tolerances``,
``fallback_trailing_mode``) are written with operators that broadcast (``&``, ``np.maximum``); the
functions the kernels compile call no other function of this module (numba compiles each alone). This
module imports neither numba nor anything of the engines: the analytic map and the reference engine
do not need them.

The linear algebra of each mode pair (the KKT system of the impulses) is not the rule and stays with
each route: ``Biped`` solves it with LAPACK, the batch stacked, the kernels by Gaussian elimination.

Modes are small integers (``MODE_STICK``, ``MODE_SLIDE``, ``MODE_LIFT``), named by
``CONTACT_MODES``. Leg 0 is the trailing (old stance) foot, leg 1 the landing (swing) foot.
"""

from __future__ import annotations

import math

import numpy as np

#: A foot held (no slip: its contact point stops, its impulse inside the cone |Ix| <= mu Iy).
MODE_STICK = 0
#: A foot sliding: it stops vertically, Ix = -mu Iy sign(vx+), moving the way the impulse opposes.
MODE_SLIDE = 1
#: A foot lifting: no impulse, moving up.
MODE_LIFT = 2
#: Names of the modes, by code.
CONTACT_MODES = ("stick", "slide", "lift")
#: Every mode allowed (a bit per mode code), for ``mode_attempts``' ``landing_mask``.
ALL_MODES = 0b111

#: Order of preference of the landing foot's modes.
LANDING_ORDER = (MODE_STICK, MODE_SLIDE, MODE_LIFT)
#: Order of preference of the trailing foot's modes. Lifting (no impulse) comes before sliding: as
#: mu -> inf a slide with a vanishing normal impulse and a finite tangential one becomes consistent
#: next to the lift-off, and the no-slip model's choice is the lift.
TRAILING_ORDER = (MODE_STICK, MODE_LIFT, MODE_SLIDE)
#: A sliding foot's directions of slip, in the order they are tried.
SLIDE_DIRECTIONS = (1.0, -1.0)
#: At most this many mode pairs are tried (4 options per foot: stick, slide +1, slide -1, lift).
MAX_MODE_PAIRS = 16

#: Tolerance of the mode checks (a lifting foot's separating velocity, a normal impulse, the friction
#: cone), relative to the largest |q'e| and the largest momentum |De q'e| [-].
IMPACT_TOLERANCE = 1e-10
#: Floor of those two scales, which keeps them positive at rest [m/s; kg m/s].
IMPACT_SCALE_FLOOR = 1e-12

#: Verdicts of an impact (``failure``): admissible, the landing foot slips, no impact at all.
FAILURE_NONE = 0
FAILURE_SLIP = 1
FAILURE_INADMISSIBLE = 2
#: Their names (``ImpactResult.failure``; "impact_inadmissible" is also the run's outcome).
FAILURES = ("", "slip", "impact_inadmissible")

#: Names of the two cases the frictionless-limit model had (landing foot held, trailing foot held
#: or lifting); every other mode pair is named "landing/trailing" (``"stick/slide"``).
LEGACY_CASES = {("stick", "stick"): "both_stay", ("stick", "lift"): "lift_off"}

BOUNCE_REASON = "impact: the landing foot bounces off (no impulse, moving up)"
NO_MODE_REASON_NO_SLIP = ("impact: neither case is consistent (held, the old stance foot would be pulled down; "
                          "released, it would move into the ground)")


def landing_mask(modes) -> int:
    """The bit mask of the landing modes allowed, from their names (``Biped.impact``'s ``landing``)."""
    mask = 0
    for name in modes:
        mask |= 1 << CONTACT_MODES.index(name)
    return mask


def landing_friction(mu_landing, mask):
    """The landing foot's Coulomb coefficient as the rule uses it: a landing that may not slide is
    held whatever impulse it needs (its cone is not enforced, mu = inf), which is what a gait
    designer constrains [-]."""
    if mask & (1 << MODE_SLIDE):
        return mu_landing
    return math.inf


def mode_attempts(mu_landing, mu_trailing, mask):
    """The mode pairs an impact tries, in order of preference: rows (landing mode, its slip
    direction, trailing mode, its slip direction) of an array (n, 4); a direction is 0 for a foot
    that does not slide.

    The landing foot's modes in ``LANDING_ORDER`` (those of ``mask``), for each the trailing foot's
    in ``TRAILING_ORDER``; a sliding foot in each of ``SLIDE_DIRECTIONS``, and only with a finite
    coefficient. The first pair that is consistent (``mode_consistent`` at both feet) is the impact.
    """
    out = np.zeros((MAX_MODE_PAIRS, 4))
    # a slide is tried once per direction, and only with a finite coefficient; a held or lifting foot once
    slides2 = len(SLIDE_DIRECTIONS) if math.isfinite(mu_landing) else 0
    slides1 = len(SLIDE_DIRECTIONS) if math.isfinite(mu_trailing) else 0
    n = 0
    for mode2 in LANDING_ORDER:
        if not mask & (1 << mode2):
            continue
        for mode1 in TRAILING_ORDER:
            for o2 in range(slides2 if mode2 == MODE_SLIDE else 1):
                for o1 in range(slides1 if mode1 == MODE_SLIDE else 1):
                    out[n, 0] = mode2
                    out[n, 1] = SLIDE_DIRECTIONS[o2] if mode2 == MODE_SLIDE else 0.0
                    out[n, 2] = mode1
                    out[n, 3] = SLIDE_DIRECTIONS[o1] if mode1 == MODE_SLIDE else 0.0
                    n += 1
    return out[:n]


def mode_tolerances(scale_v, scale_i):
    """(tol_v, tol_i) of the mode checks from the largest |q'e| [m/s, rad/s] and the largest
    momentum |De q'e| [kg m/s, kg m^2/s] of the pre-impact state (scalars or arrays)."""
    return (IMPACT_TOLERANCE * np.maximum(scale_v, IMPACT_SCALE_FLOOR),
            IMPACT_TOLERANCE * np.maximum(scale_i, IMPACT_SCALE_FLOOR))


def mode_consistent(mode, direction, ix, iy, vx, vy, mu, tol_v, tol_i):
    """Whether one foot's impulse (ix, iy) [N s] and post-impact contact velocity (vx, vy) [m/s] fit
    its mode under Coulomb's law at an inelastic impact: held, a non-negative normal impulse inside
    the cone (no cone with mu = inf); sliding, a non-negative normal impulse and the contact moving
    the way ``direction`` says; lifting, the contact moving up. ``mode``, ``direction`` and ``mu``
    are scalars; the impulse, velocity and tolerances may be arrays (a batch)."""
    if mode == MODE_STICK:
        if math.isinf(mu):
            return iy >= -tol_i
        # |Ix| - mu Iy carries round-off tol_i from Ix and mu tol_i from Iy: the cone's tolerance is
        # (1 + mu) tol_i, or a large mu would amplify a vanishing impulse's round-off (D312)
        return (iy >= -tol_i) & (abs(ix) <= mu * iy + (1.0 + mu) * tol_i)
    if mode == MODE_SLIDE:
        return (iy >= -tol_i) & (direction * vx > tol_v)
    return vy > tol_v


def fallback_trailing_mode(iy_trailing_held):
    """With no consistent pair, the impact reported is the held one, with the trailing foot released
    (``MODE_LIFT``) when held pulls it down (Iy < 0), as the frictionless-limit model did: the
    trailing foot's mode from its held normal impulse [N s] (a scalar or an array)."""
    return MODE_STICK + (MODE_LIFT - MODE_STICK) * (iy_trailing_held < 0.0)


def failure(found, landing_mode):
    """The verdict (``FAILURE_*``) of an impact: no consistent pair, or a landing foot that lifts
    (bounces off), is inadmissible; one that slides makes the new stance foot slip."""
    if not found:
        return FAILURE_INADMISSIBLE
    if landing_mode == MODE_SLIDE:
        return FAILURE_SLIP
    if landing_mode == MODE_LIFT:
        return FAILURE_INADMISSIBLE
    return FAILURE_NONE


def failure_reason(found, landing_mode, held_impulses, mu_landing, mu_trailing) -> tuple[str, str]:
    """(failure name, reason in words) of an impact; ("", "") when it is admissible.

    Parameters
    ----------
    found : bool
        Whether a consistent pair was found.
    landing_mode : int
        The landing foot's mode used.
    held_impulses : array_like (2, 2) or None
        The held impact's impulses [[Ix1, Iy1], [Ix2, Iy2]] [N s] when no pair was consistent.
    mu_landing, mu_trailing : float
        The Coulomb coefficients as the rule used them (``landing_friction``) [-].
    """
    code = failure(found, landing_mode)
    if code == FAILURE_NONE:
        return "", ""
    if not found:
        return FAILURES[code], no_mode_reason(held_impulses, max(mu_landing, mu_trailing))
    if code == FAILURE_SLIP:
        return FAILURES[code], (f"impact: the landing foot slides (it needs |Ix|/Iy > {mu_landing:g}): the new "
                                "stance foot slips")
    return FAILURES[code], BOUNCE_REASON


def no_mode_reason(held_impulses, mu) -> str:
    """Why no mode pair is consistent, with the held impact's normal impulses at a finite mu."""
    if math.isinf(mu):
        return NO_MODE_REASON_NO_SLIP
    (_, iy1), (_, iy2) = held_impulses
    return (f"impact: no consistent combination of stick, slide and lift at mu = {mu:g} (held: Iy1 = "
            f"{iy1:.3g}, Iy2 = {iy2:.3g} N s)")


def case_name(landing: str, trailing: str) -> str:
    """The impact's case from its (landing, trailing) mode names: ``LEGACY_CASES``' names, else
    ``"landing/trailing"``."""
    return LEGACY_CASES.get((landing, trailing), f"{landing}/{trailing}")
