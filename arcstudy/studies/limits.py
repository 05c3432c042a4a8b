"""Columns for friction at impact and the limits along the stance (issue 11), shared by the
stability and optimize studies."""

from __future__ import annotations

import math

from ..model.biped import ImpactResult
from .tables import STABILITY_LIMIT_COLUMNS

#: Joint names of the torque columns, in the order of the input matrix B.
JOINTS = ("knee1", "knee2", "hip1", "hip2")

#: The limits along the stance (the declared limit columns but the impact's own).
STANCE_COLUMNS = tuple(c.name for c in STABILITY_LIMIT_COLUMNS if not c.name.startswith(("impact_", "friction_")))


def impact_columns(imp: ImpactResult) -> dict:
    """The impact's mode pair and each foot's friction ratio."""
    return {"impact_modes": "/".join(imp.modes), "impact_solutions": len(imp.consistent),
            "friction_landing": imp.friction_landing, "friction_trailing": imp.friction_trailing}


def stance_columns(biped, path, pm, xi_pre: float, points: int = 401) -> dict:
    """Limits along the step after pre-impact ``xi_pre``; NaN when there is no completed step."""
    from ..analysis.limits import stance_limits  # scipy.optimize: ~0.4 s of every worker's start, for an opt-in

    if not (math.isfinite(xi_pre) and xi_pre > pm.xi_min):
        return {name: math.nan for name in STANCE_COLUMNS}
    lim = stance_limits(biped, path, pm, xi_pre, points=points)
    return {"stance_friction": lim.friction_ratio, "stance_normal_force": lim.normal_force,
            "clearance": lim.clearance,
            **{f"max_torque_{j}": float(t) for j, t in zip(JOINTS, lim.max_torques)},
            "speed": lim.speed}
