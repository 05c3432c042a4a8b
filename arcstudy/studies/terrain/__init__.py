"""The terrain study (rough ground): steps to a fall on random ground."""

from __future__ import annotations

from ..spec import SIMULATOR_KERNELS, study
from .options import TerrainOptions
from .tables import POLICY, TERRAIN, TERRAIN_RUNS, TERRAIN_STEPS, TERRAIN_SURVIVAL

# the point function: a controller list or a gait library first (controlled.py), else point.py's
SPEC = study("terrain", TerrainOptions, [TERRAIN, TERRAIN_RUNS, TERRAIN_SURVIVAL, TERRAIN_STEPS, POLICY],
             "Steps to a fall on random ground: Monte Carlo, Markov chain, gait sensitivity norm.",
             point="controlled", kernels=SIMULATOR_KERNELS)
