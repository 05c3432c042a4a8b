"""Passive study: the compass-gait walker with arc feet on a slope, one row per point.

Per point (foot radius ``robot.radius``, the ``passive:`` options): the period-one gait continued
along its branch from R = 0 (``analysis.passive.gait_at``), the three eigenvalues of its linearised
Poincaré map, the speed and totter modes, step length, period and speed, and the basin in the scaled
initial stance rate. Where the branch does not reach the point the row says so (``no_gait``).

The physics is imported when a point runs (the table is declared in ``tables``).
"""

from __future__ import annotations

import math


def passive_params(robot, options):
    """The walker of a point: ``robot.radius`` and ``robot.gravity``, the rest from ``passive:``."""
    from arcstudy.model.passive import PassiveParams

    return PassiveParams(radius=robot.radius, leg_length=options.leg_length, hip_mass=options.hip_mass,
                         leg_mass=options.leg_mass, leg_com=options.leg_com, leg_inertia=options.leg_inertia,
                         gravity=robot.gravity, slope=options.slope)


def run_point(robot, gait, options) -> dict:
    """Table ``passive``: one row."""
    from arcstudy.analysis import passive as walk

    params = passive_params(robot, options)
    row = {"radius": params.radius, "radius_ratio": params.radius / params.leg_length, "slope": params.slope,
           "gait_found": False}
    if params.radius >= params.leg_length:
        return {"passive": [{**row, "status": "radius_not_below_leg_length"}]}
    gait = walk.gait_at(params)
    if not gait.found:
        return {"passive": [{**row, "status": gait.status}]}
    step = walk.step_map(params, gait.state)
    length = walk.step_length(params, gait.state, step.pre)
    row.update(gait_found=True, step_length=length, step_period=step.period, speed=length / step.period)
    modes = walk.modes(gait)
    if modes is None:
        return {"passive": [{**row, "status": "no_modes"}]}
    moduli = [abs(v) for v in modes.eigenvalues]
    row.update(eig1_abs=moduli[0], eig2_abs=moduli[1], eig3_abs=moduli[2], speed_mode=abs(modes.speed_mode),
               speed_mode_alignment=modes.alignment, totter_mode=abs(modes.totter_mode),
               spectral_radius=modes.spectral_radius, stable=bool(modes.spectral_radius < 1.0))
    if options.basin:
        low, high = walk.basin_edges(gait, options.basin_steps)
        row.update(basin_low=low, basin_high=high)
    else:
        row.update(basin_low=math.nan, basin_high=math.nan)
    return {"passive": [{**row, "status": "ok"}]}


def _settings():
    from arcstudy.analysis.passive import SOLVER_SETTINGS

    return dict(SOLVER_SETTINGS)


def __getattr__(name):
    # the provenance reads SOLVER_SETTINGS; importing the analysis only then keeps TABLES cheap
    if name == "SOLVER_SETTINGS":
        return _settings()
    raise AttributeError(name)
