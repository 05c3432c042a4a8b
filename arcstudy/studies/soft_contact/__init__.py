"""The soft-contact study: the same gait on MuJoCo's soft-contact plant."""

from __future__ import annotations

from ..spec import SIMULATOR_KERNELS, study
from .options import SoftContactOptions
from .tables import TABLES

SPEC = study("soft_contact", SoftContactOptions, TABLES,
             "The same gait on MuJoCo's soft-contact plant: cycle, period, speed, delta2 (issue 24).",
             kernels=SIMULATOR_KERNELS)
