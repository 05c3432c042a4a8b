"""What every study does first: calibrate the torso angle if asked, design the path, read the map."""

from __future__ import annotations

import math
from contextlib import contextmanager
from dataclasses import dataclass

from ..analysis.calibration import CalibrationError, calibrate_torso_design
from ..analysis.poincare import PoincareMap, poincare_map
from ..analysis.speed import calibrate_torso_for_speed, speed_target, step_length
from ..control.reference import ReferencePath, design_reference
from ..control.tracking import Gains
from ..model.biped import Biped
from ..model.params import GaitParams, RobotParams


class PointFailure(Exception):
    """A point that cannot be studied for a physical reason: becomes a row with this status."""

    def __init__(self, status: str, reason: str):
        super().__init__(reason)
        self.status, self.reason = status, reason


@dataclass
class Gait:
    """A designed gait: the robot, the (possibly calibrated) gait, its path and its map."""

    robot: RobotParams
    gait: GaitParams
    biped: Biped
    path: ReferencePath
    map: PoincareMap
    calibrated: bool


#: While ``reusing_designs`` is active: the designed gaits ``prepare`` made, by its arguments.
_DESIGNS: dict | None = None


@contextmanager
def reusing_designs():
    """Within the block ``prepare`` designs (and calibrates) each (robot, gait, calibration) once and
    returns the same ``Gait`` again: for a point that runs the same study several times (the terrain
    study's controllers compared), whose calibration is otherwise repeated per run."""
    global _DESIGNS
    outer = _DESIGNS
    _DESIGNS = {} if outer is None else outer
    try:
        yield
    finally:
        _DESIGNS = outer


def prepare(robot: RobotParams, gait: GaitParams, calibrate_xi: float | None = None,
            require_admissible: bool = True, calibrate_speed: float | str | None = None) -> Gait:
    """Design the gait; with ``calibrate_xi`` the torso angle is chosen so that xi_c equals it.

    With ``calibrate_speed`` [m/s] (which wins over ``calibrate_xi``) it is chosen so that the
    cycle's average walking speed equals it; ``"paper"`` is the paper robot's speed
    (``arcstudy.analysis.speed.speed_target``).

    Raises
    ------
    PointFailure
        ``calibration_failed`` or ``impact_inadmissible``.
    """
    if _DESIGNS is None:
        return _prepare(robot, gait, calibrate_xi, require_admissible, calibrate_speed)
    key = repr((robot, gait, calibrate_xi, require_admissible, calibrate_speed))
    if key not in _DESIGNS:
        try:
            _DESIGNS[key] = _prepare(robot, gait, calibrate_xi, require_admissible, calibrate_speed)
        except PointFailure as failure:
            _DESIGNS[key] = failure
    found = _DESIGNS[key]
    if isinstance(found, PointFailure):
        raise found
    return found


def _prepare(robot: RobotParams, gait: GaitParams, calibrate_xi: float | None = None,
             require_admissible: bool = True, calibrate_speed: float | str | None = None) -> Gait:
    """``prepare`` itself (no reuse)."""
    calibrated = False
    biped = path = pm = None
    calibrate_speed = speed_target(calibrate_speed)
    if calibrate_speed is not None or (calibrate_xi is not None and math.isfinite(calibrate_xi)):
        try:
            if calibrate_speed is not None:
                torso = calibrate_torso_for_speed(robot, gait, calibrate_speed)
            else:  # the calibration's own design of the gait it found: not designed again
                torso, biped, path, pm = calibrate_torso_design(robot, gait, calibrate_xi)
        except CalibrationError as exc:
            if require_admissible:
                raise PointFailure("calibration_failed", str(exc)) from None
        else:
            gait = gait.replace(torso_angle=torso)
            calibrated = True
    if path is None:
        biped = Biped(robot)
        path = design_reference(biped, gait)
    if require_admissible and not path.impact.admissible:
        raise PointFailure("impact_inadmissible", path.impact.reason)
    return Gait(robot, gait, biped, path, poincare_map(biped, path) if pm is None else pm, calibrated)


def require_walkable_cycle(g: Gait, sim=None) -> None:
    """Check that the gait's cycle can be started from: it exists, xi_c lies above the lower basin
    edge xi_min (below it the step from the cycle is not completed), and, with ``sim``, one level
    step from the cycle's state completes in the full simulation.

    What every study that starts from the cycle does first, so that a cycle that cannot walk is a
    row saying so instead of a mesh, a bisection or a walk built on a step that never ends.

    Parameters
    ----------
    g : Gait
    sim : Simulator, optional
        The study's simulator (its gains, tolerances and friction decide the level step).

    Raises
    ------
    PointFailure
        ``no_cycle``; ``rocked_back`` (xi_c <= xi_min); or the level step's outcome.
    """
    xi_c, xi_min = g.map.xi_c, g.map.xi_min
    if not math.isfinite(xi_c):
        raise PointFailure("no_cycle", "the analytic map has no cycle to start from")
    if not xi_c > xi_min:
        raise PointFailure("rocked_back", f"the cycle's xi_c = {xi_c:.4g} is not above the lower basin edge "
                                          f"xi_min = {xi_min:.4g}: its first level step is not completed")
    if sim is None:
        return
    from ..sim.hybrid import cycle_start_state  # the physics of the step, only where one is simulated
    q0, dq0 = cycle_start_state(g.biped, g.path, xi_c)
    level = sim.run(q0, dq0, 1, record=False)
    if level.status != "ok":
        raise PointFailure(level.status, f"the cycle does not complete a level step: {level.reason}")


def base_row(g: Gait) -> dict:
    """Columns every study's rows start with."""
    return {"radius": g.robot.radius, "step_angle": g.gait.step_angle,
            "torso_angle": g.gait.torso_angle, "leg_length": g.robot.leg_length}


def failure_rows(table: str, robot: RobotParams, gait: GaitParams, failure: PointFailure) -> dict:
    row = {"radius": robot.radius, "step_angle": gait.step_angle, "torso_angle": gait.torso_angle,
           "leg_length": robot.leg_length, "status": failure.status, "reason": failure.reason}
    return {table: [row]}


def gains_from(options) -> Gains:
    """The tracking gains of a walking section: ``kp``/``kd`` where given, else critically damped at ``omega``."""
    if options.kp is not None or options.kd is not None:
        omega = options.omega
        kp = tuple(options.kp) if options.kp is not None else (omega ** 2,) * 4
        kd = tuple(options.kd) if options.kd is not None else (2 * omega,) * 4
        return Gains(kp=kp, kd=kd)
    return Gains.critically_damped(options.omega)


def start_xi(g, options) -> float:
    """Pre-impact xi of the step before the first: the cycle's xi_c (or ``xi_pre``), times ``xi_scale``."""
    xi = options.xi_pre if options.xi_pre is not None else g.map.xi_c
    if xi is None or not math.isfinite(xi):
        raise PointFailure("no_start", "no cycle to start from: set simulation.xi_pre")
    return options.xi_scale * xi


def step_lengths(g, steps) -> list:
    """Per step record, the advance of the contact point [m]: the next step's origin minus its own;
    the last step's is the path's (its length on level ground)."""
    origins = [rec.x_origin for rec in steps]
    return [b - a for a, b in zip(origins, origins[1:])] + ([step_length(g.biped, g.path)] if steps else [])
