"""Walking speed of a cycle from the analytic map, and the torso angle that gives a target speed.

A target xi_c only means something for one robot: the same xi_c is a different speed on a heavier
or taller machine. The average walking speed carries across robots, so a study may calibrate the
torso angle at impact to a speed instead.

On the path the zero dynamics give ``th3'^2 = 2 xi(th3) / I_sigma(th3)^2`` with
``xi(th3) = delta_ss(th3)^2 xi_start + V(th3)`` (``arcstudy.analysis.poincare``), so the step
lasts

    T = int_{th3_f}^{th3_i} I_sigma(th3) / sqrt(2 xi(th3)) dth3,

and the average speed is the step length (advance of the contact point) over T. The integral is
taken on the map's own Chebyshev nodes, integrated exactly as a Chebyshev series.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from scipy.optimize import brentq

from ..control.reference import ReferencePath, design_reference
from ..model.biped import Biped
from ..model.paper import PAPER_SPEED, PAPER_SPEED_RADIUS, PAPER_XI_C
from ..model.params import GaitParams, RobotParams
from .calibration import CalibrationError, calibrate_torso_angle
from .poincare import PoincareMap, poincare_map, spectral_operators


def step_length(biped: Biped, path: ReferencePath) -> float:
    """Advance of the contact point over one step [m]: the new contact point's abscissa.

    The stance foot has rolled from th3_i down to th3_f; the step ends with the swing foot's contact
    point on the ground, measured from the origin the rolling constraint fixes at th3 = 0.
    """
    return float(biped.swing_foot(path.q(path.th3_f))[0] + biped.robot.radius * path.th3_i)


def step_duration(pm: PoincareMap, xi_pre: float) -> float:
    """Duration of the step after an impact from pre-impact ``xi_pre`` [s]; inf if it is not completed.

    Parameters
    ----------
    pm : PoincareMap
        The gait's map (its zero dynamics on Chebyshev nodes).
    xi_pre : float
        xi just before the impact that starts the step [(kg m^2/s)^2].
    """
    if not pm.completes_step(xi_pre):
        return math.inf
    zd = pm.zd
    values = zd.values
    nodes = len(values["G"])
    xi_start = pm.delta_sigma ** 2 * xi_pre
    xi = np.exp(2.0 * values["G"]) * (xi_start + values["W"])
    if np.any(xi <= 0.0):
        return math.inf
    dt_dth3 = np.abs(values["I_sigma"]) / np.sqrt(2.0 * xi)
    half = 0.5 * (zd.th3_i - zd.th3_f)
    # int_end integrates from th3_i down to th3_f: the duration is minus that.
    return float(-half * (spectral_operators(nodes, 2)["int_end"] @ dt_dth3))


def cycle_speed(biped: Biped, path: ReferencePath, pm: PoincareMap) -> float:
    """Average walking speed on the gait's cycle [m/s]; NaN when the gait has no cycle."""
    xi_c = pm.xi_c
    if not (math.isfinite(xi_c) and xi_c > 0.0):
        return float("nan")
    duration = step_duration(pm, xi_c)
    if not math.isfinite(duration) or duration <= 0.0:
        return float("nan")
    return step_length(biped, path) / duration


def speed_of_gait(biped: Biped, gait: GaitParams) -> float:
    """Cycle speed of the designed gait [m/s]; NaN for an inadmissible impact or no cycle."""
    path = design_reference(biped, gait)
    if not path.impact.admissible:
        return float("nan")
    return cycle_speed(biped, path, poincare_map(biped, path))


def calibrate_torso_for_speed(robot: RobotParams, gait: GaitParams, speed: float,
                              search=(-0.3, 0.3), samples: int = 25, xtol: float = 1e-12) -> float:
    """Torso angle at impact [rad] whose cycle walks at ``speed`` [m/s] on average.

    Scans ``samples`` angles over ``search`` for a bracket of ``speed(torso) - speed`` among the
    angles that have a cycle, then refines it with Brent's method (the same scheme as
    ``calibrate_torso_angle`` for a target xi_c).

    Raises
    ------
    CalibrationError
        When no torso angle in ``search`` brackets the target speed.
    """
    biped = Biped(robot)

    def miss(torso):
        return _speed_or_halt(biped, gait.replace(torso_angle=float(torso))) - speed

    angles = np.linspace(search[0], search[1], samples)
    values = np.array([miss(a) for a in angles])
    if np.any(values == 0.0):
        return float(angles[np.flatnonzero(values == 0.0)[0]])
    brackets = np.flatnonzero(np.isfinite(values[:-1]) & np.isfinite(values[1:]) & (values[:-1] * values[1:] < 0))
    for k in brackets:
        root = float(brentq(miss, angles[k], angles[k + 1], xtol=xtol))
        # A bracket across delta2 = 1 (xi_c jumps from +inf to -inf) is a sign change without
        # a root: keep looking.
        if abs(miss(root)) <= 1e-6 * speed:
            return root
    reached = values[np.isfinite(values)] + speed
    if reached.size:
        seen = f"cycle speeds range over [{reached.min():.4g}, {reached.max():.4g}] m/s"
    else:
        seen = "no torso angle gives an admissible impact"
    where = f"[{search[0]:g}, {search[1]:g}] rad"
    raise CalibrationError(f"no torso angle in {where} gives a cycle at {speed:g} m/s at R = {robot.radius:g} m "
                           f"({seen})")


def _speed_or_halt(biped: Biped, gait: GaitParams) -> float:
    """Cycle speed [m/s], 0 where the cycle has vanished through V = 0 (xi_c -> 0 continuously:
    the speed goes like sqrt(xi_c)), NaN for an inadmissible impact."""
    path = design_reference(biped, gait)
    if not path.impact.admissible:
        return float("nan")
    pm = poincare_map(biped, path)
    signed_xi = pm.V / (1.0 - pm.delta2)
    if signed_xi <= 0.0:
        return 0.0
    speed = cycle_speed(biped, path, pm)
    return 0.0 if not math.isfinite(speed) else speed


def speed_target(calibrate_speed: float | str | None) -> float | None:
    """A ``calibrate_speed`` option as a speed [m/s]: ``"paper"`` (PAPER_SPEED) is ``paper_speed()``;
    a number or None is itself."""
    return paper_speed() if calibrate_speed == PAPER_SPEED else calibrate_speed


@lru_cache(maxsize=1)
def paper_speed() -> float:
    """The paper robot's average speed on its calibrated cycle [m/s].

    Table 1's robot (``RobotParams()``) with the paper's gait (``GaitParams()``) at its nominal foot
    radius R = 0.5 m, the torso angle calibrated so that xi_c = 16.27 (Table 2). A robot file that
    states no speed of its own calibrates to this one.
    """
    robot = RobotParams().replace(radius=PAPER_SPEED_RADIUS)
    gait = GaitParams()
    torso = calibrate_torso_angle(robot, gait, PAPER_XI_C)
    return speed_of_gait(Biped(robot), gait.replace(torso_angle=torso))
