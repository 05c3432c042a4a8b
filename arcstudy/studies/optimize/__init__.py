"""The optimize study: the best reference path under limits, checked by the full simulation;
with ``require:`` the front of cost against MFPT and the decision (derived tables)."""

from __future__ import annotations

from ..spec import SIMULATOR_KERNELS, study
from .options import OptimizeOptions
from .tables import DECISION, RADIUS_SCORES, TABLES

SPEC = study("optimize", OptimizeOptions, [*TABLES, DECISION, RADIUS_SCORES],
             "Optimised reference path under friction, force, clearance, torque and speed "
             "limits, checked by the full simulation (issue 11); with require: the front of cost "
             "against MFPT and the decision (issue 20).",
             kernels=SIMULATOR_KERNELS, summarize="arcstudy.studies.optimize.front:summarize")
