"""The Floquet study: eigenvalues of the full-order step map at the cycle."""

from __future__ import annotations

from ..spec import SIMULATOR_KERNELS, study
from .tables import FLOQUET
from .options import FloquetOptions

SPEC = study("floquet", FloquetOptions, [FLOQUET], "Eigenvalues of the full-order step map at the cycle, against delta2.",
             kernels=SIMULATOR_KERNELS)
