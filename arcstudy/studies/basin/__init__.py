"""The basin study (Fig 10): the basin of attraction from the analytic map, checked by simulation."""

from __future__ import annotations

from ..spec import SIMULATOR_KERNELS, study
from .tables import BASIN, BASIN_CHECKS, BASIN_GRID
from .options import BasinOptions

SPEC = study("basin", BasinOptions, [BASIN, BASIN_GRID, BASIN_CHECKS],
             "Basin of attraction: xi_min, xi_max, map iterations, simulation checks (Fig 10).",
             kernels=SIMULATOR_KERNELS,
             reproduces=("fig10",))
