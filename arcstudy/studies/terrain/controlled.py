"""The terrain study's entry point: a list of controllers, a gait library, or ``terrain.run_point``.

``control:`` as a list compares its controllers on the same ground (``control.compare_controllers``);
``control.library`` switches gaits by the controlled chain's policy (``terrain.policy``); anything
else (no control, a re-timed path, event feedback) is the terrain study itself (``terrain.point``).
"""

from __future__ import annotations

from ..control import compare_controllers
from .point import SOLVER_SETTINGS as _TERRAIN_SETTINGS
from .point import run_point as _terrain_point
from .policy import run_library_point

SOLVER_SETTINGS = dict(_TERRAIN_SETTINGS)


def run_point(robot, gait, options) -> dict:
    """The terrain study's tables of one point under its ``control:`` section."""
    control = getattr(options, "control", None)
    if isinstance(control, tuple):
        return compare_controllers(run_point, robot, gait, options)
    if control is not None and control.library is not None:
        return run_library_point(robot, gait, options)
    return _terrain_point(robot, gait, options)
