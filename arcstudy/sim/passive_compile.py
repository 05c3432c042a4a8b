"""Build, cache and load the passive walker's compiled kernels (numba).

One module is written to the cache directory: the passive walker's generated functions
(``codegen.load_generated(derivation="passive")``), an ``njit`` and a ``<name>_into`` wrapper for
each (the biped's compiled module is made the same way, by the helpers imported below), and the
kernels of ``sim/passive_kernels.py``. Its name is a hash of that source and the numba version, so
numba's cache beside it never hands back machine code of another model or kernel. Compiling takes
~10-20 s once per cache directory (``analysis.passive.warm_up``).
"""

from __future__ import annotations

import hashlib
import importlib.util
import inspect
import os
import sys
import tempfile
from functools import lru_cache
from pathlib import Path

from ..model.codegen import cache_dir, load_generated
from ..model.jit import MODEL_JIT_OPTIONS, _into_source, _numba_version

KERNELS_SOURCE = Path(__file__).resolve().with_name("passive_kernels.py")


def compose_source(model_source: str, model) -> str:
    """Generated passive model + njit + ``_into`` wrappers + ``passive_kernels.py``."""
    parts = [model_source, "", "# --- added by arcstudy.sim.passive_compile ------------------------------",
             "from numba import njit", ""]
    for name, shape in model.SHAPES.items():
        args = tuple(inspect.signature(getattr(model, name)).parameters)
        size = 1
        for n in shape:
            size *= n
        parts.append(f"{name} = njit({MODEL_JIT_OPTIONS})({name})")
        parts.append(_into_source(name, args, size))
        parts.append("")
    parts.append("# --- arcstudy/sim/passive_kernels.py ------------------------------------------")
    parts.append(KERNELS_SOURCE.read_text())
    return "\n".join(parts)


@lru_cache(maxsize=1)
def load_passive_kernels():
    """The compiled module (written to the cache directory on first use; numba compiles or loads
    each kernel on its first call)."""
    model, info = load_generated(derivation="passive")
    source = compose_source(Path(info["path"]).read_text(), model)
    key = hashlib.sha256((source + _numba_version()).encode()).hexdigest()[:16]
    directory = cache_dir()
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / f"passive_kernels_{key}.py"
    if not path.exists():
        fd, tmp = tempfile.mkstemp(dir=directory, prefix=path.name, suffix=".tmp")
        with os.fdopen(fd, "w") as fh:
            fh.write(source)
        os.replace(tmp, path)
    name = f"arcstudy_passive_{key}"
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # numba's cache looks functions up by module
    spec.loader.exec_module(module)
    return module
