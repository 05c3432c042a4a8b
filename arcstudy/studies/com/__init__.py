"""The CoM study (Figs 5-6): the CoM path over a step and its velocity across the impact."""

from __future__ import annotations

from ..spec import study
from .tables import COM, COM_PATH, SIMPLE_MODEL
from .options import ComOptions

SPEC = study("com", ComOptions, [COM, COM_PATH, SIMPLE_MODEL],
             "CoM path over a step and CoM velocity across the impact, the simple model beside (Figs 5-6).",
             reproduces=("fig05", "fig06"))
