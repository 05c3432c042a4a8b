"""Columns for friction at impact and the limits along the stance (issue 11), shared by the
stability and optimize studies."""

from __future__ import annotations

import math

from ..analysis.limits import stance_limits
from ..model.biped import ImpactResult

#: Joint names of the torque columns, in the order of the input matrix B.
JOINTS = ("knee1", "knee2", "hip1", "hip2")

#: Column -> description with unit (the stability study's COLUMNS style).
IMPACT_COLUMNS = {
    "impact_modes": "contact modes at impact, landing/trailing foot: stick | slide | lift each",
    "impact_solutions": "number of consistent mode pairs (1 = unique; 0 = none) [-]",
    "friction_landing": "|Ix|/Iy of the landing foot's impulse [-]",
    "friction_trailing": "|Ix|/Iy of the trailing (old stance) foot's impulse; 0 when it lifts [-]",
}
STANCE_COLUMNS = {
    "stance_friction": "max |R_x|/R_y along the cyclic step [-]",
    "stance_normal_force": "min R_y / (M g) along the cyclic step [-]",
    "clearance": "min swing-foot height over th3 in [0.8 th3_f, 0.8 th3_i] [m]",
    **{f"torque_{j}": f"max |torque| of the {j[:-1]} {j[-1]} actuator along the cyclic step "
                      f"[{'N' if j.startswith('knee') else 'N m'}]" for j in JOINTS},
    "speed": "average walking speed of the cyclic step [m/s]",
}


def impact_columns(imp: ImpactResult) -> dict:
    """The impact's mode pair and each foot's friction ratio."""
    return {"impact_modes": "/".join(imp.modes), "impact_solutions": len(imp.consistent),
            "friction_landing": imp.friction_landing, "friction_trailing": imp.friction_trailing}


def stance_columns(biped, path, pm, xi_pre: float, points: int = 401) -> dict:
    """Limits along the step after pre-impact ``xi_pre``; NaN when there is no completed step."""
    if not (math.isfinite(xi_pre) and xi_pre > pm.xi_min):
        return {name: math.nan for name in STANCE_COLUMNS}
    lim = stance_limits(biped, path, pm, xi_pre, points=points)
    return {"stance_friction": lim.friction_ratio, "stance_normal_force": lim.normal_force,
            "clearance": lim.clearance,
            **{f"torque_{j}": float(t) for j, t in zip(JOINTS, lim.max_torques)},
            "speed": lim.speed}
