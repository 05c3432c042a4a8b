"""Build, cache and load the passive walker's compiled kernels (numba).

One module is written to the cache directory: the passive walker's generated functions
(``codegen.load_generated(derivation="passive")``, with their ``<name>_into(args..., out)``
flavour), an ``njit`` of each, and the kernels of ``sim/passive_kernels.py``. Its name is a hash of
that source and the numba version, so numba's cache beside it never hands back machine code of
another model or kernel. Compiling takes ~10-20 s once per cache directory
(``analysis.passive.warm_up``).
"""

from __future__ import annotations

import hashlib
from functools import lru_cache
from importlib.metadata import version
from pathlib import Path

from ..model.codegen import cache_dir, import_file, load_generated, write_atomic

KERNELS_SOURCE = Path(__file__).resolve().with_name("passive_kernels.py")

#: numba options of the model functions: numpy's error model (a division by zero gives inf/NaN,
#: which fails the step as data, instead of raising).
JIT_OPTIONS = "cache=True, error_model='numpy'"


def compose_source(model_source: str, model) -> str:
    """Generated passive model + an njit per ``_into`` function + ``passive_kernels.py``."""
    jitted = [f"{name}_into = njit({JIT_OPTIONS})({name}_into)" for name in model.SHAPES]
    return "\n".join([model_source, "from numba import njit", *jitted, "",
                      "# --- arcstudy/sim/passive_kernels.py ------------------------------------------",
                      KERNELS_SOURCE.read_text()])


@lru_cache(maxsize=1)
def load_passive_kernels():
    """The compiled module (written to the cache directory on first use; numba compiles or loads
    each kernel on its first call)."""
    model, info = load_generated(derivation="passive")
    source = compose_source(Path(info["path"]).read_text(), model)
    key = hashlib.sha256((source + version("numba")).encode()).hexdigest()[:16]
    path = cache_dir() / f"passive_kernels_{key}.py"
    if not path.exists():
        write_atomic(path, source)
    return import_file(path, f"arcstudy_passive_{key}", register=True)
