"""The CoM study (Figs 5-6): the CoM path over a step and its velocity across the impact."""

from __future__ import annotations

from ..spec import study
from .tables import COM, COM_PATH
from .options import ComOptions

SPEC = study("com", ComOptions, [COM, COM_PATH], "CoM path over a step and CoM velocity across the impact (Figs 5-6).")
