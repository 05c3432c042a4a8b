"""The energy study (Fig 12): actuator work per cyclic step."""

from __future__ import annotations

from ..spec import study
from .tables import ENERGY
from .options import EnergyOptions

SPEC = study("energy", EnergyOptions, [ENERGY],
             "Actuator work per cyclic step, net and absolute, cost of transport (Fig 12).",
             reproduces=("fig12",))
