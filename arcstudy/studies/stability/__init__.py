"""The stability study (Figs 8-9): the analytic Poincaré map of each gait."""

from __future__ import annotations

import math

from ...model.params import GaitParams, RobotParams
from ..spec import LazyBatch, study
from .tables import STABILITY
from .options import StabilityOptions


def no_slip_only(robot: RobotParams, gait: GaitParams) -> str | None:
    """The batched stability map solves the impact without slip: gait.friction must be null (inf)."""
    if math.isfinite(gait.friction):
        return (f"the batched map covers the no-slip impact only (gait.friction: null), this point has "
                f"friction {gait.friction:g}; set batched: false")
    return None


SPEC = study("stability", StabilityOptions, [STABILITY],
             "Analytic Poincaré map: delta_ss, delta_sigma, delta^2, V, xi_c, case, basin edge.",
             run_batch=LazyBatch("stability.point"), batch_refusal=no_slip_only,
             reproduces=("fig08", "fig09"))
