"""The step-height study (rough ground): the largest single step down and up the cycle survives."""

from __future__ import annotations

from ..spec import SIMULATOR_KERNELS, study
from .options import StepHeightOptions
from .tables import STEP_HEIGHT, STEP_HEIGHT_EDGES

SPEC = study("step_height", StepHeightOptions, [STEP_HEIGHT, STEP_HEIGHT_EDGES],
             "Largest single step down and up that the cycle survives (rough ground).", kernels=SIMULATOR_KERNELS)
