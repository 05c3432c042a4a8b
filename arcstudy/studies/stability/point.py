"""Stability study (paper Figs 8–9): design the gait, then read its analytic Poincaré map.

One point = one (robot, gait). The row holds the map's coefficients, the fixed point and its case,
the lower basin edge, and what the impact needed (its case, the friction it requires).
"""

from __future__ import annotations

import math

from ...analysis.poincare import DEFAULT_NODES, poincare_map
from ...control.reference import design_reference
from ...model.biped import Biped
from ...model.params import GaitParams, RobotParams
from ..limits import impact_columns, stance_columns

#: Recorded in the provenance of every table this study writes.
SOLVER_SETTINGS = {"quadrature": "Chebyshev interpolation + exact integration",
                   "chebyshev_nodes": DEFAULT_NODES}

def run_point(robot: RobotParams, gait: GaitParams, options=None) -> dict:
    """One stability point: reference-path design + analytic Poincaré map -> ``{"stability": [row]}``.

    The columns are declared in ``arcstudy.studies.stability.tables.STABILITY`` (units there). ``options``
    (``StabilityOptions``, optional): ``limits`` adds the limits along the cycle's stance.
    """
    biped = Biped(robot)
    path = design_reference(biped, gait)
    imp = path.impact
    iy = imp.impulses[:, 1]
    row = {
        "radius": robot.radius,
        "leg_length": robot.leg_length,
        "step_angle": gait.step_angle,
        "torso_angle": gait.torso_angle,
        "th3_i": path.th3_i,
        "th3_f": path.th3_f,
        "delta_th3": path.delta_th3,
        "contact_distance": 2.0 * (robot.leg_length - robot.radius) * math.sin(gait.step_angle / 2.0),
        "impact_case": imp.case,
        "friction_required": imp.friction_required,
        "stance_impulse_share": float(iy[0] / iy.sum()) if iy.sum() != 0 else math.nan,
    }
    row.update(impact_columns(imp))  # issue 11
    if not imp.admissible:
        row["status"] = imp.failure or "impact_inadmissible"
        row["reason"] = imp.reason
        return {"stability": [row]}
    pm = poincare_map(biped, path)
    row.update({
        "delta_ss": pm.delta_ss,
        "delta_sigma": pm.delta_sigma,
        "delta2": pm.delta2,
        "V": pm.V,
        "xi_c": pm.xi_c,
        "case": pm.case,
        "xi_min": pm.xi_min,
        "xi_min_start": pm.xi_min_start,
        "cycle_completes": bool(pm.xi_c > pm.xi_min) if math.isfinite(pm.xi_c) else False,
        "th3_crest": pm.th3_crest,
        "I_sigma_i": pm.I_sigma_i,
        "I_sigma_f": pm.I_sigma_f,
        "status": "ok",
        "reason": "",
    })
    if options is not None and options.limits:  # issue 11: limits along the cycle (opt-in: ~5x the map's cost)
        row.update(stance_columns(biped, path, pm, pm.xi_c))
    control = getattr(options, "control", None)
    if control is not None and control.active:  # issue 21: the closed loop's multipliers
        from ..common import Gait
        from ..control import stability_columns

        row.update(stability_columns(Gait(robot, gait, biped, path, pm, False), control))
    return {"stability": [row]}


def run_batch(pairs, options=None) -> dict:
    """The stability table of many points at once (``stability: {batched: true}``), as columns.

    ``studies.stability.batch`` evaluates the map for the whole chunk (equal to ``run_point`` to
    round-off, not bitwise); each declared column comes as one Arrow array (the map's null where
    the impact is inadmissible, as ``run_point`` leaves them), with ``batch_index`` naming each
    row's point (one row per point).
    """
    import numpy as np
    import pyarrow as pa

    from .batch import MAP_COLUMNS, stability_columns
    from .tables import STABILITY

    values, admissible = stability_columns(pairs)
    columns = {column.name: pa.array(values[column.name], type=column.arrow_field().type, from_pandas=True,
                                     mask=~admissible if column.name in MAP_COLUMNS else None)
               for column in (*STABILITY.columns, STABILITY.column("status")) if column.name in values}
    return {"stability": {**columns, "batch_index": np.arange(len(pairs))}}
