"""numba-compiled model functions and simulation kernels, cached on disk.

The generated model (``codegen``) is plain Python with ``math``; numba compiles it as it stands. One
module is written to the cache directory: the generated model source, an ``njit(cache=True)`` for
each scalar function, a ``<name>_into(args..., out)`` wrapper per function that fills a flat float
array (the generated functions return tuples that mix floats and integer zeros), and the kernels of
``arcstudy/sim/fast_kernels.py``. Its name is keyed by a hash of all three sources and the numba
version, so numba's own cache (``__pycache__/`` beside it) can never hand back machine code built from
another model or another kernel.

Compiling everything takes tens of seconds once per cache directory; afterwards a fresh process loads
the machine code from the cache in about a second. Importing this module imports numba: the
reference simulator and the analytic map never do.
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import sys
import tempfile
import time
from functools import lru_cache
from pathlib import Path

from .codegen import cache_dir, load_generated

#: numba options of the model functions, as source text. numpy's error model: a division by zero
#: gives inf/NaN (and the integration then fails as data) instead of raising. No fast-math: it was
#: measured to gain 3 % and would change results at round-off; nor inline='always' (no gain).
MODEL_JIT_OPTIONS = "cache=True, error_model='numpy'"

_KERNELS = Path(__file__).resolve().parent.parent / "sim" / "fast_kernels.py"


def _into_source(name: str, args: tuple, size: int) -> str:
    lines = [f"def {name}_into({', '.join(args)}, out):", f"    r = {name}({', '.join(args)})"]
    lines += [f"    out[{i}] = r[{i}]" for i in range(size)]
    lines.append(f"{name}_into = njit({MODEL_JIT_OPTIONS})({name}_into)")
    return "\n".join(lines)


def compose_source(model_source: str, model) -> str:
    """The compiled module's source: generated model + njit + ``_into`` wrappers + kernels."""
    import inspect

    parts = [model_source, "", "# --- added by arcstudy.model.jit -------------------------------------",
             "from numba import njit", ""]
    for name, shape in model.SHAPES.items():
        args = tuple(inspect.signature(getattr(model, name)).parameters)
        size = 1
        for n in shape:
            size *= n
        parts.append(f"{name} = njit({MODEL_JIT_OPTIONS})({name})")
        parts.append(_into_source(name, args, size))
        parts.append("")
    parts.append("# --- arcstudy/sim/fast_kernels.py ---------------------------------------------")
    parts.append(_KERNELS.read_text())
    return "\n".join(parts)


@lru_cache(maxsize=1)
def _numba_version() -> str:
    from importlib.metadata import version

    return version("numba")


_LOADED: dict = {}


def load_kernels():
    """The compiled module (written to the cache directory on first use).

    Returns
    -------
    module, dict
        The module, and ``{"path", "key", "seconds"}`` (time to write and import it; numba compiles
        or loads each kernel lazily, on its first call: see ``warm_up``).
    """
    model, info = load_generated()
    model_path = Path(info["path"])
    model_source = model_path.read_text()
    h = hashlib.sha256()
    h.update(model_source.encode())
    h.update(_KERNELS.read_bytes())
    h.update(Path(__file__).read_bytes())
    h.update(_numba_version().encode())
    key = h.hexdigest()[:16]
    if key in _LOADED:
        return _LOADED[key]
    start = time.perf_counter()
    path = cache_dir() / f"fast_{key}.py"
    if not path.exists():
        source = compose_source(model_source, model)
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
        with os.fdopen(fd, "w") as fh:
            fh.write(source)
        os.replace(tmp, path)
    name = f"arcstudy_fast_{key}"
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # numba's cache looks functions up by module
    spec.loader.exec_module(module)
    result = (module, {"path": str(path), "key": key, "seconds": time.perf_counter() - start})
    _LOADED[key] = result
    return result


def warm_up() -> float:
    """Compile (or load from numba's cache) every kernel the fast simulator calls; seconds taken.

    Runs each kernel once on a dummy state of the default robot, so that the first real step
    pays nothing.
    """
    import numpy as np
    from scipy.integrate._ivp import dop853_coefficients as dop

    from .params import RobotParams

    start = time.perf_counter()
    kern, _ = load_kernels()
    p = RobotParams().vector()
    coeffs = np.zeros((4, 5))
    coeffs[1, 0] = np.pi
    coeffs[2, 0] = coeffs[3, 0] = 0.8
    gains = np.full(4, 100.0)
    settings = np.zeros(kern.S_SIZE)
    settings[kern.S_FRICTION] = 1.0
    settings[kern.S_MASS] = 19.0
    settings[kern.S_GRAVITY] = 9.81
    settings[kern.S_TH3_GUARD] = -1.0
    settings[kern.S_RTOL] = settings[kern.S_ATOL] = 1e-6
    x0 = np.array([0.8, 0.8, np.pi, np.pi, 0.0, 0.0, 0.0, 0.0, 0.0, -0.5])
    coefs = dop853_arrays(dop)
    out = kern.integrate_step(x0, 0.0, 1e-3, p, coeffs, gains, gains, settings, *coefs)
    n = out[1]
    kern.sample_step(out[2], out[3], out[4], n, 0.0, float(out[2][n - 1]), 20, 1, 0, 0.0,
                     p, coeffs, gains, gains, settings)
    kern.interpolate(out[2], out[3], out[4], n, np.array([0.0]))
    kern.closed_loop_outputs(x0, p, coeffs, gains, gains, settings)
    kern.repeat_closed_loop(x0, p, coeffs, gains, gains, settings, 1)
    return time.perf_counter() - start


def dop853_arrays(dop=None):
    """(A, B, C, E3, E5) of DOP853, from scipy's tableau, as contiguous float arrays."""
    import numpy as np

    if dop is None:
        from scipy.integrate._ivp import dop853_coefficients as dop
    n = dop.N_STAGES
    return (np.ascontiguousarray(dop.A[:n, :n], float), np.ascontiguousarray(dop.B, float),
            np.ascontiguousarray(dop.C[:n], float), np.ascontiguousarray(dop.E3, float),
            np.ascontiguousarray(dop.E5, float))
