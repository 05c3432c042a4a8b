"""The calibration study (Table 2): the torso angle that gives the cycle a target xi_c or speed."""

from __future__ import annotations

from ..spec import study
from .tables import CALIBRATION
from .options import CalibrationOptions

SPEC = study("calibration", CalibrationOptions, [CALIBRATION],
             "Torso angle at impact that gives the cycle a target xi_c (Table 2).",
             reproduces=("table02",))
