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


def _cycle_terms(biped: Biped, gait: GaitParams):
    """(V, delta2) of the designed gait; (NaN, NaN) when its impact is inadmissible."""
    path = design_reference(biped, gait)
    if not path.impact.admissible:
        return float("nan"), float("nan")
    pm = poincare_map(biped, path)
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
    biped = Biped(robot)

    def terms(torso):
        return _cycle_terms(biped, gait.replace(torso_angle=float(torso)))

    def miss(torso):
        return cycle_xi(biped, gait.replace(torso_angle=float(torso))) - xi_target

    angles = np.linspace(search[0], search[1], samples)
    cycles = [terms(a) for a in angles]
    values = np.array([V / (1.0 - d2) if math.isfinite(d2) else math.nan for V, d2 in cycles]) - xi_target
    tolerance = RESIDUAL_TOLERANCE * max(1.0, abs(xi_target))
    rejected = []
    for k in range(samples - 1):
        a, b, fa, fb = angles[k], angles[k + 1], values[k], values[k + 1]
        if not (np.isfinite(fa) and np.isfinite(fb) and fa * fb <= 0.0):
            continue
        if (1.0 - cycles[k][1]) * (1.0 - cycles[k + 1][1]) < 0.0:
            rejected.append(f"the sign change over [{a:.4g}, {b:.4g}] rad is the pole delta2 = 1 "
                            f"(delta2 - 1 goes from {cycles[k][1] - 1:+.2e} to {cycles[k + 1][1] - 1:+.2e}), "
                            f"not a root")
            continue
        root = float(a) if fa == 0.0 else float(brentq(miss, a, b, xtol=xtol))
        residual = miss(root)
        if abs(residual) <= tolerance:
            return root
        rejected.append(f"at {root:.6g} rad the residual V/(1 - delta2) - target is {residual:.3g}")
    finite = values[np.isfinite(values)] + xi_target
    seen = (f"V/(1 - delta2) ranges over [{finite.min():.4g}, {finite.max():.4g}]" if finite.size
            else "no torso angle gives an admissible impact")
    why = "; ".join([seen] + rejected)
    raise CalibrationError(
        f"no torso angle in [{search[0]:g}, {search[1]:g}] rad gives xi_c = {xi_target:g} "
        f"at R = {robot.radius:g} m ({why})")
