"""Choose the torso angle at impact so that the cycle has a given xi_c (paper Table 2)."""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from ..control.reference import design_reference
from ..model.biped import Biped
from ..model.params import GaitParams, RobotParams
from .poincare import poincare_map


class CalibrationError(ValueError):
    """No torso angle in the search range gives the target xi_c."""


#: A root must satisfy |V/(1 - delta2) - target| <= this, relative to max(1, |target|).
RESIDUAL_TOLERANCE = 1e-6


def _design(biped: Biped, gait: GaitParams):
    """(path, map) of the designed gait; the map is None when its impact is inadmissible."""
    path = design_reference(biped, gait)
    return path, (poincare_map(biped, path) if path.impact.admissible else None)


def _cycle_terms(biped: Biped, gait: GaitParams, designed=None):
    """(V, delta2) of the designed gait (``designed``: its ``_design``, if already made); (NaN,
    NaN) when its impact is inadmissible."""
    _, pm = _design(biped, gait) if designed is None else designed
    if pm is None:
        return float("nan"), float("nan")
    return pm.V, pm.delta2


def cycle_xi(biped: Biped, gait: GaitParams) -> float:
    """V / (1 - delta2) of the designed gait, signed (continuous through V = 0, where the cycle
    disappears); NaN when its impact is inadmissible. Equals xi_c where a cycle exists."""
    V, delta2 = _cycle_terms(biped, gait)
    return V / (1.0 - delta2) if math.isfinite(delta2) else float("nan")


def calibrate_torso_angle(robot: RobotParams, gait: GaitParams, xi_target: float,
                          search=(-0.3, 0.3), samples: int = 25, xtol: float = 1e-12) -> float:
    """Torso angle at impact [rad] whose cycle has ``xi_c = xi_target`` [(kg m^2/s)^2].

    Scans ``samples`` angles over ``search`` for a bracket of ``xi_c - xi_target`` (points without
    a cycle are skipped), refines it with Brent's method and checks the residual there. A sign
    change across the pole delta2 = 1 (where V/(1 - delta2) jumps from one infinity to the other)
    is no root, and neither is a point whose residual exceeds ``RESIDUAL_TOLERANCE``: the scan
    goes on to the next bracket.

    Raises
    ------
    CalibrationError
        When no torso angle in ``search`` gives the target; the message says why.
    """
    return calibrate_torso_design(robot, gait, xi_target, search, samples, xtol)[0]


def calibrate_torso_design(robot: RobotParams, gait: GaitParams, xi_target: float,
                           search=(-0.3, 0.3), samples: int = 25, xtol: float = 1e-12):
    """``calibrate_torso_angle``, and the design it found: (torso angle [rad], biped, path, map),
    the path and map those of ``gait.replace(torso_angle=torso)`` (so a caller need not design
    them again).

    The scan evaluates its angles in order and only as far as the first accepted bracket (the
    rest only to say why there is none), and no angle is designed twice: Brent's method returns
    an angle it has evaluated, whose residual is then read back. The root is the one a full scan
    gives, bit for bit (``tests/test_calibration.py``).
    """
    biped = Biped(robot)
    designs = {}

    def designed(torso):
        torso = float(torso)
        if torso not in designs:
            designs[torso] = _design(biped, gait.replace(torso_angle=torso))
        return designs[torso]

    def terms(torso):
        return _cycle_terms(biped, None, designed(torso))

    def miss(torso):
        V, delta2 = terms(torso)
        return (V / (1.0 - delta2) if math.isfinite(delta2) else float("nan")) - xi_target

    angles = np.linspace(search[0], search[1], samples)
    cycles = {}

    def cycle(k):
        if k not in cycles:
            cycles[k] = terms(angles[k])
        return cycles[k]

    def value(k):
        V, d2 = cycle(k)
        return (V / (1.0 - d2) if math.isfinite(d2) else math.nan) - xi_target

    tolerance = RESIDUAL_TOLERANCE * max(1.0, abs(xi_target))
    rejected = []
    for k in range(samples - 1):
        a, b, fa, fb = angles[k], angles[k + 1], value(k), value(k + 1)
        if not (np.isfinite(fa) and np.isfinite(fb) and fa * fb <= 0.0):
            continue
        if (1.0 - cycle(k)[1]) * (1.0 - cycle(k + 1)[1]) < 0.0:
            rejected.append(f"the sign change over [{a:.4g}, {b:.4g}] rad is the pole delta2 = 1 "
                            f"(delta2 - 1 goes from {cycle(k)[1] - 1:+.2e} to {cycle(k + 1)[1] - 1:+.2e}), "
                            f"not a root")
            continue
        root = float(a) if fa == 0.0 else float(brentq(miss, a, b, xtol=xtol))
        residual = miss(root)
        if abs(residual) <= tolerance:
            return (root, biped, *designed(root))
        rejected.append(f"at {root:.6g} rad the residual V/(1 - delta2) - target is {residual:.3g}")
    values = np.array([value(k) for k in range(samples)])
    finite = values[np.isfinite(values)] + xi_target
    seen = (f"V/(1 - delta2) ranges over [{finite.min():.4g}, {finite.max():.4g}]" if finite.size
            else "no torso angle gives an admissible impact")
    why = "; ".join([seen] + rejected)
    raise CalibrationError(
        f"no torso angle in [{search[0]:g}, {search[1]:g}] rad gives xi_c = {xi_target:g} "
        f"at R = {robot.radius:g} m ({why})")
