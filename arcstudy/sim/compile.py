"""Build, cache and load the compiled kernels of the fast integrator (numba).

The generated model (``model.codegen``) is plain Python with ``math``; numba compiles it as it
stands. One module is written to the cache directory: the generated model source, an
``njit(cache=True)`` for each scalar function, a ``<name>_into(args..., out)`` wrapper per function
that fills a flat float array (the generated functions return tuples that mix floats and integer
zeros), the outcome codes of ``sim.outcomes`` and the kernels of ``sim/fast_kernels.py``. Its name
is a hash of that whole source and the numba version, so numba's own cache (``__pycache__/`` beside
it) can never hand back machine code built from another model, kernel or outcome table.

Concurrent cold processes compile once: the first to take the cache's file lock writes the module
(never rewriting one that exists: numba keys its cache on the source file's time stamp) and
compiles every kernel; the others wait for the lock and load the machine code from the cache. Each
compilation appends a line to ``fast_<key>.compiled``. Importing this module does not import numba;
loading the kernels does (the reference integrator and the analytic map never do).
"""

from __future__ import annotations

import fcntl
import hashlib
import importlib.util
import inspect
import os
import sys
import tempfile
import time
from contextlib import contextmanager
from functools import lru_cache
from pathlib import Path

from ..model.codegen import cache_dir, load_generated
from .outcomes import constants_source

#: numba options of the model functions, as source text. numpy's error model: a division by zero
#: gives inf/NaN (and the integration then fails as data) instead of raising. No fast-math: it was
#: measured to gain 3 % and would change results at round-off; nor inline='always' (no gain).
MODEL_JIT_OPTIONS = "cache=True, error_model='numpy'"

KERNELS_SOURCE = Path(__file__).resolve().with_name("fast_kernels.py")


def _into_source(name: str, args: tuple, size: int) -> str:
    lines = [f"def {name}_into({', '.join(args)}, out):", f"    r = {name}({', '.join(args)})"]
    lines += [f"    out[{i}] = r[{i}]" for i in range(size)]
    lines.append(f"{name}_into = njit({MODEL_JIT_OPTIONS})({name}_into)")
    return "\n".join(lines)


#: How an ``_at`` wrapper passes each argument group of a generated function, from a state x.
_AT_ARGUMENTS = {"q": "(x[0], x[1], x[2], x[3], x[4])", "dq": "(x[5], x[6], x[7], x[8], x[9])", "p": "p",
                 "qe": "(x[0], x[1], x[2], x[3], x[4], x[5], x[6])"}


def _at_source(name: str, args: tuple, size: int) -> str:
    """``<name>_at(x, p, out, offset)``: the function at the state x (q = x[:5], q' = x[5:]) into
    ``out[offset:offset + size]``. The kernels' hot path calls these: passing scalars and an offset
    instead of array slices (``x[:5]``, ``work[a:b]``) was measured to cut a generated row's call
    from 0.20 to 0.06 us (slices cost numba a view and its reference counting per call)."""
    lines = [f"def {name}_at(x, p, out, offset):",
             f"    r = {name}({', '.join(_AT_ARGUMENTS[a] for a in args)})"]
    lines += [f"    out[offset + {i}] = r[{i}]" for i in range(size)]
    lines.append(f"{name}_at = njit({MODEL_JIT_OPTIONS})({name}_at)")
    return "\n".join(lines)


def compose_source(model_source: str, model) -> str:
    """The compiled module's source: generated model + njit + ``_into`` wrappers + outcome codes
    + kernels."""
    parts = [model_source, "", "# --- added by arcstudy.sim.compile -------------------------------------",
             "from numba import njit", ""]
    for name, shape in model.SHAPES.items():
        args = tuple(inspect.signature(getattr(model, name)).parameters)
        size = 1
        for n in shape:
            size *= n
        parts.append(f"{name} = njit({MODEL_JIT_OPTIONS})({name})")
        parts.append(_into_source(name, args, size))
        if set(args) <= set(_AT_ARGUMENTS):
            parts.append(_at_source(name, args, size))
        parts.append("")
    parts.append("# --- arcstudy.sim.outcomes ------------------------------------------------------")
    parts.append(constants_source())
    parts.append(impact_constants_source())
    parts.append("")
    parts.append("# --- arcstudy/sim/fast_kernels.py ---------------------------------------------")
    parts.append(KERNELS_SOURCE.read_text())
    return "\n".join(parts)


def impact_constants_source() -> str:
    """``MODE_<NAME> = <code>`` for ``model.biped.CONTACT_MODES`` and the orders the compiled impact
    tries them in (``LANDING_ORDER``, ``TRAILING_ORDER_CODES``), and the tolerance of its mode checks
    (``IMPACT_TOLERANCE``, ``IMPACT_SCALE_FLOOR``), from the model's own tables."""
    from ..model.biped import CONTACT_MODES, IMPACT_SCALE_FLOOR, IMPACT_TOLERANCE, TRAILING_ORDER

    lines = [f"MODE_{name.upper()} = {code}" for code, name in enumerate(CONTACT_MODES)]
    lines.append(f"LANDING_ORDER = {tuple(range(len(CONTACT_MODES)))!r}")
    lines.append(f"TRAILING_ORDER_CODES = {tuple(CONTACT_MODES.index(m) for m in TRAILING_ORDER)!r}")
    lines.append(f"IMPACT_TOLERANCE = {IMPACT_TOLERANCE!r}")
    lines.append(f"IMPACT_SCALE_FLOOR = {IMPACT_SCALE_FLOOR!r}")
    return "\n".join(lines)


@lru_cache(maxsize=1)
def _numba_version() -> str:
    from importlib.metadata import version

    return version("numba")


@contextmanager
def _locked(path: Path):
    """An exclusive advisory lock on ``path`` (created if absent), held for the block."""
    with open(path, "a") as fh:
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh.fileno(), fcntl.LOCK_UN)


_LOADED: dict = {}


def load_kernels():
    """The compiled module, every kernel compiled (or loaded from numba's cache).

    Returns
    -------
    module, dict
        The module, and ``{"path", "key", "seconds", "compiled"}``: seconds to write, import and
        (when the cache was cold) compile it; ``compiled`` says whether this process compiled.
    """
    model, info = load_generated()
    source = compose_source(Path(info["path"]).read_text(), model)
    key = hashlib.sha256((source + _numba_version()).encode()).hexdigest()[:16]
    if key in _LOADED:
        return _LOADED[key]
    start = time.perf_counter()
    directory = cache_dir()
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / f"fast_{key}.py"
    log = directory / f"fast_{key}.compiled"
    compiled = False
    with _locked(directory / f"fast_{key}.lock"):
        if not path.exists():
            fd, tmp = tempfile.mkstemp(dir=directory, prefix=path.name, suffix=".tmp")
            with os.fdopen(fd, "w") as fh:
                fh.write(source)
            os.replace(tmp, path)  # under the lock: nobody else writes it
        name = f"arcstudy_fast_{key}"
        spec = importlib.util.spec_from_file_location(name, path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module  # numba's cache looks functions up by module
        spec.loader.exec_module(module)
        if not log.exists():
            seconds = exercise(module)
            with open(log, "a") as fh:
                fh.write(f"pid {os.getpid()} compiled in {seconds:.1f} s\n")
            compiled = True
    result = (module, {"path": str(path), "key": key, "seconds": time.perf_counter() - start,
                       "compiled": compiled})
    _LOADED[key] = result
    return result


def exercise(kern) -> float:
    """Call every kernel once on a dummy state of the default robot, with the argument types of
    real use (so numba compiles, or loads from its cache, exactly what a simulation needs);
    seconds taken."""
    import numpy as np

    from ..model.params import RobotParams

    start = time.perf_counter()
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
    coefs = dop853_arrays()
    out = kern.integrate_step(x0, 0.0, 1e-3, p, coeffs, gains, gains, settings, *coefs)
    n = out[1]
    kern.sample_step(out[2], out[3], out[4], n, 0.0, float(out[2][n - 1]), 20, 1, 0, 0.0,
                     p, coeffs, gains, gains, settings)
    kern.interpolate(out[2], out[3], out[4], n, np.array([0.0]))
    kern.closed_loop_outputs(x0, p, coeffs, gains, gains, settings)
    kern.repeat_closed_loop(x0, p, coeffs, gains, gains, settings, 1)
    kern.integrator_rhs(x0, p, coeffs, gains, gains, settings)
    pair = np.empty((2, 2))
    kern.impact_coulomb(x0, p, 1.0, 1.0, np.empty(5), np.empty(5), np.empty(7), pair, pair.copy(),
                        pair.copy(), np.empty((kern.MAX_MODE_PAIRS, 2), np.int64))
    kern.run_steps(x0, 1, np.zeros(0), 1e-3, 200.0, 1, 1e-6, -1.0, p, coeffs, gains, gains, settings, *coefs)
    kern.momentum_xi(x0, p, np.empty(5))
    return time.perf_counter() - start


def warm_up() -> float:
    """Compile (or load from numba's cache) every kernel the fast integrator calls; seconds taken.

    Call it once before starting worker processes: they then load machine code instead of each
    compiling it (``run_sweep`` does, for studies that use the fast engine).
    """
    start = time.perf_counter()
    kern, info = load_kernels()
    if not info["compiled"]:
        exercise(kern)
    return time.perf_counter() - start


def dop853_arrays():
    """(A, B, C, E3, E5) of DOP853, from scipy's tableau, as contiguous float arrays."""
    import numpy as np
    from scipy.integrate._ivp import dop853_coefficients as dop

    n = dop.N_STAGES
    return (np.ascontiguousarray(dop.A[:n, :n], float), np.ascontiguousarray(dop.B, float),
            np.ascontiguousarray(dop.C[:n], float), np.ascontiguousarray(dop.E3, float),
            np.ascontiguousarray(dop.E5, float))
