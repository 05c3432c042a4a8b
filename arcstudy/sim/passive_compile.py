"""Load the passive walker's compiled kernels (numba, ``sim/passive_kernels.py``) and keep their
cache right: they cache in ``cache_dir()/passive_<key>/``, the key a hash of the kernels' file, the
generated passive model they compile (``arcstudy/model/generated/passive.py``) and the numba
version, so numba never hands back machine code of another model or kernel (as the biped's
engine, D302). Compiling takes ~10-20 s once per cache directory (``analysis.passive.warm_up``).
Importing this module does not import numba.
"""

from __future__ import annotations

import hashlib
import importlib
from functools import lru_cache
from importlib.metadata import version
from pathlib import Path

from ..model.codegen import cache_dir, generated_path

KERNELS_SOURCE = Path(__file__).resolve().with_name("passive_kernels.py")


@lru_cache(maxsize=1)
def passive_key() -> str:
    """A hash of the passive kernels' file, the generated passive model and the numba version."""
    h = hashlib.sha256()
    for path in (KERNELS_SOURCE, generated_path("passive")):
        h.update(path.read_bytes())
    h.update(version("numba").encode())
    return h.hexdigest()[:16]


def passive_cache_dir() -> Path:
    """Where numba caches the passive kernels' machine code."""
    return cache_dir() / f"passive_{passive_key()}"


@lru_cache(maxsize=1)
def load_passive_kernels():
    """The passive kernels' module (numba compiles or loads each kernel on its first call)."""
    return importlib.import_module(f"{__package__}.passive_kernels")
