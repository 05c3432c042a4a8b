"""Choose the torso angle at impact so that the cycle has a given xi_c (paper Table 2)."""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from ..control.reference import design_reference
from ..model.biped import Biped
from ..model.params import GaitParams, RobotParams
from .poincare import poincare_map


class CalibrationError(ValueError):
    """No torso angle in the search range gives the target xi_c."""


def cycle_xi(biped: Biped, gait: GaitParams) -> float:
    """V / (1 - delta2) of the designed gait, signed (continuous through V = 0, where the cycle
    disappears); NaN when its impact is inadmissible. Equals xi_c where a cycle exists."""
    path = design_reference(biped, gait)
    if not path.impact.admissible:
        return float("nan")
    pm = poincare_map(biped, path)
    return pm.V / (1.0 - pm.delta2)


def calibrate_torso_angle(robot: RobotParams, gait: GaitParams, xi_target: float,
                          search=(-0.3, 0.3), samples: int = 25, xtol: float = 1e-12) -> float:
    """Torso angle at impact [rad] whose cycle has ``xi_c = xi_target`` [(kg m^2/s)^2].

    Scans ``samples`` angles over ``search`` for a bracket of ``xi_c - xi_target`` (points without
    a cycle are skipped), then refines it with Brent's method.

    Raises
    ------
    CalibrationError
        When no torso angle in ``search`` brackets the target.
    """
    biped = Biped(robot)

    def miss(torso):
        return cycle_xi(biped, gait.replace(torso_angle=float(torso))) - xi_target

    angles = np.linspace(search[0], search[1], samples)
    values = np.array([miss(a) for a in angles])
    for k in range(samples - 1):
        a, b, fa, fb = angles[k], angles[k + 1], values[k], values[k + 1]
        if np.isfinite(fa) and np.isfinite(fb) and fa * fb <= 0.0:
            if fa == 0.0:
                return float(a)
            return float(brentq(miss, a, b, xtol=xtol))
    finite = values[np.isfinite(values)] + xi_target
    seen = (f"V/(1 - delta2) ranges over [{finite.min():.4g}, {finite.max():.4g}]" if finite.size
            else "no torso angle gives an admissible impact")
    raise CalibrationError(
        f"no torso angle in [{search[0]:g}, {search[1]:g}] rad gives xi_c = {xi_target:g} "
        f"at R = {robot.radius:g} m ({seen})")
