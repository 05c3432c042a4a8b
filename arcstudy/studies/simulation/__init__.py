"""The simulation study (Figs 3, 4, 11): the full-order hybrid simulation, step by step."""

from __future__ import annotations

from ..spec import SIMULATOR_KERNELS, study
from .tables import SIMULATION, TRAJECTORY
from .options import SimulationOptions

SPEC = study("simulation", SimulationOptions, [SIMULATION, TRAJECTORY],
             "Full-order hybrid simulation, step by step against the analytic map (Figs 3, 4, 11).",
             kernels=SIMULATOR_KERNELS,
             reproduces=("fig03", "fig04", "fig11"))
