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
compiles the entry points it needs (``load_kernels(kernels)``: a study's simulations need
``run_steps`` alone, which compiles most of the others as its callees); the others wait for the
lock and load the machine code from the cache. Each compilation appends a line naming its entry
points to ``fast_<key>.compiled``, and is logged (logger ``arcstudy.cold_start``: ``run_sweep``
prints it, so a cold cache's first sweep says what it is waiting for). Importing this module does
not import numba; loading the kernels does (the reference integrator and the analytic map never do).
"""

from __future__ import annotations

import fcntl
import hashlib
import importlib.util
import inspect
import logging
import os
import sys
import tempfile
import threading
import time
from contextlib import contextmanager
from functools import lru_cache
from pathlib import Path

from .. import COLD_START_LOGGER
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


#: Lock files this process holds, with their depth: a nested ``_locked`` on the same file (a kernel
#: whose warm-up loads kernels again) re-enters instead of waiting on its own lock. flock locks
#: belong to an open file description, so a second ``open`` + ``flock`` in the holder would block.
_HELD: dict[str, int] = {}


@contextmanager
def _locked(path: Path):
    """An exclusive advisory lock on ``path`` (created if absent), held for the block; re-entrant
    within one process."""
    name = str(Path(path).resolve())
    if _HELD.get(name):
        _HELD[name] += 1
        try:
            yield
        finally:
            _HELD[name] -= 1
        return
    with open(path, "a") as fh:
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX)
        _HELD[name] = 1
        try:
            yield
        finally:
            _HELD.pop(name, None)
            fcntl.flock(fh.fileno(), fcntl.LOCK_UN)


_LOADED: dict = {}

#: Logger of the one-off work of a cold cache (the kernels' compilation); ``run_sweep`` prints it.
log = logging.getLogger(COLD_START_LOGGER)

#: The kernels Python calls (their callees are compiled with them), in the order ``warm_up``
#: compiles them.
ENTRY_POINTS = ("run_steps", "impact_coulomb", "momentum_xi", "integrate_step", "sample_step",
                "interpolate", "closed_loop_outputs", "repeat_closed_loop", "integrator_rhs")
#: What a study's simulations need: ``Simulator.run`` by the compiled step loop (the rest compiles
#: on first use, e.g. ``impact_coulomb`` to name an inadmissible impact).
STUDY_KERNELS = ("run_steps",)
#: Seconds between the "still compiling" lines of a long compilation.
HEARTBEAT_SECONDS = 10.0


def _module(key: str, source: str):
    """Write (once) and import the compiled module of ``key``; no kernel is compiled yet."""
    directory = cache_dir()
    path = directory / f"fast_{key}.py"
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
    return module, path


def compiled_kernels(log_path: Path) -> set:
    """The entry points a cache directory's log says were compiled (their machine code is cached)."""
    try:
        lines = log_path.read_text().splitlines()
    except FileNotFoundError:
        return set()
    return {name for line in lines for name in line.partition(": ")[2].split()}


def load_kernels(kernels=STUDY_KERNELS):
    """The compiled module, with the entry points ``kernels`` compiled (or loaded from numba's cache).

    Under the cache's file lock: an entry point the log (``fast_<key>.compiled``) does not list is
    compiled here (``exercise``), and the log gets a line; concurrent cold processes wait and load
    it. Other entry points compile on first call.

    Returns
    -------
    module, dict
        The module, and ``{"path", "key", "seconds", "compiled"}``: seconds to write, import and
        compile or load ``kernels``; ``compiled``: the entry points this process compiled.
    """
    model, info = load_generated()
    source = compose_source(Path(info["path"]).read_text(), model)
    key = hashlib.sha256((source + _numba_version()).encode()).hexdigest()[:16]
    wanted = tuple(kernels)
    if key in _LOADED and set(wanted) <= _LOADED[key][1]["ready"]:
        return _LOADED[key]
    start = time.perf_counter()
    directory = cache_dir()
    directory.mkdir(parents=True, exist_ok=True)
    log_path = directory / f"fast_{key}.compiled"
    compiled = []
    if key not in _LOADED and (directory / f"fast_{key}.py").exists() and set(wanted) <= compiled_kernels(log_path):
        # All compiled already: load without the lock, which only orders writers. Two workers of a
        # sweep that start together then load at once instead of one after the other (~0.5 s of
        # CPU each; numba's cache files are written by atomic renames, safe to read meanwhile).
        module = _module(key, source)[0]
        result = (module, {"path": str(directory / f"fast_{key}.py"), "key": key,
                           "seconds": time.perf_counter() - start, "compiled": [], "ready": set(wanted)})
        _LOADED[key] = result
        return result
    with _locked(directory / f"fast_{key}.lock"):
        module = _LOADED[key][0] if key in _LOADED else _module(key, source)[0]
        cold = [name for name in wanted if name not in compiled_kernels(log_path)]
        for i, name in enumerate(cold, 1):
            seconds = exercise(module, [name], announce=(i, len(cold)))
            with open(log_path, "a") as fh:  # per entry point: an interrupted warm-up keeps what it compiled
                fh.write(f"pid {os.getpid()} compiled in {seconds:.1f} s: {name}\n")
            compiled.append(name)
    ready = set(wanted) | (_LOADED[key][1]["ready"] if key in _LOADED else set())
    result = (module, {"path": str(directory / f"fast_{key}.py"), "key": key,
                       "seconds": time.perf_counter() - start, "compiled": compiled, "ready": ready})
    _LOADED[key] = result
    return result


def is_compiled(kernels=STUDY_KERNELS) -> bool:
    """Whether the entry points ``kernels`` of the current model and numba are compiled in the cache
    already, so that a process would load rather than compile them (~0.05 s: the key, not the kernels)."""
    model, info = load_generated()
    source = compose_source(Path(info["path"]).read_text(), model)
    key = hashlib.sha256((source + _numba_version()).encode()).hexdigest()[:16]
    if key in _LOADED and set(kernels) <= _LOADED[key][1]["ready"]:
        return True
    return set(kernels) <= compiled_kernels(cache_dir() / f"fast_{key}.compiled")


def _dummy_arguments(kern) -> dict:
    """Arguments of the kernels' real types on a dummy state of the default robot."""
    import numpy as np

    from ..model.params import RobotParams

    coeffs = np.zeros((4, 5))
    coeffs[1, 0] = np.pi
    coeffs[2, 0] = coeffs[3, 0] = 0.8
    settings = np.zeros(kern.S_SIZE)
    settings[kern.S_FRICTION] = 1.0
    settings[kern.S_MASS] = 19.0
    settings[kern.S_GRAVITY] = 9.81
    settings[kern.S_TH3_GUARD] = -1.0
    settings[kern.S_RTOL] = settings[kern.S_ATOL] = 1e-6
    gains = np.full(4, 100.0)
    return {"p": RobotParams().vector(), "coeffs": coeffs, "gains": gains, "settings": settings,
            "x0": np.array([0.8, 0.8, np.pi, np.pi, 0.0, 0.0, 0.0, 0.0, 0.0, -0.5]), "dop": dop853_arrays()}


def _call(kern, name: str, a: dict) -> None:
    """One call of entry point ``name`` with the argument types of real use."""
    import numpy as np

    p, coeffs, gains, settings, x0, dop = a["p"], a["coeffs"], a["gains"], a["settings"], a["x0"], a["dop"]
    model = (p, coeffs, gains, gains, settings)
    if name == "run_steps":
        kern.run_steps(x0, 1, np.zeros(0), 1e-3, 200.0, 1, 1e-6, -1.0, *model, *dop, np.zeros((0, 7)))
    elif name == "impact_coulomb":
        pair = np.empty((2, 2))
        kern.impact_coulomb(x0, p, 1.0, 1.0, np.empty(5), np.empty(5), np.empty(7), pair, pair.copy(),
                            pair.copy(), np.empty((kern.MAX_MODE_PAIRS, 2), np.int64))
    elif name == "momentum_xi":
        kern.momentum_xi(x0, p, np.empty(5))
    elif name in ("integrate_step", "sample_step", "interpolate"):
        out = kern.integrate_step(x0, 0.0, 1e-3, *model, *dop)
        n = out[1]
        if name == "sample_step":
            kern.sample_step(out[2], out[3], out[4], n, 0.0, float(out[2][n - 1]), 20, 1, 0, 0.0, *model)
        if name == "interpolate":
            kern.interpolate(out[2], out[3], out[4], n, np.array([0.0]))
    elif name == "closed_loop_outputs":
        kern.closed_loop_outputs(x0, *model)
    elif name == "repeat_closed_loop":
        kern.repeat_closed_loop(x0, *model, 1)
    elif name == "integrator_rhs":
        kern.integrator_rhs(x0, *model)
    else:
        raise ValueError(f"unknown kernel {name!r}; expected one of {', '.join(ENTRY_POINTS)}")


def exercise(kern, kernels=ENTRY_POINTS, announce: tuple[int, int] | None = None) -> float:
    """Call each entry point of ``kernels`` once on a dummy state of the default robot, with the
    argument types of real use (so numba compiles, or loads from its cache, exactly what a
    simulation needs); seconds taken. ``announce``: (number, of how many) of a single entry point
    being compiled, logged (``log``) with its time, for a cold cache's first run."""
    a = _dummy_arguments(kern)
    start = time.perf_counter()
    for name in kernels:
        if announce is None:
            _call(kern, name, a)
            continue
        log.info("compiling numba kernel %d/%d %s (once per cache directory, %s)", *announce, name, cache_dir())
        began = time.perf_counter()
        with _heartbeat(name, began):
            _call(kern, name, a)
        log.info("  %s ready in %.1f s", name, time.perf_counter() - began)
    return time.perf_counter() - start


@contextmanager
def _heartbeat(name: str, began: float, every: float = HEARTBEAT_SECONDS):
    """Log ``still compiling`` every ``every`` seconds while the block runs (a compilation is
    one call that gives no progress of its own)."""
    done = threading.Event()

    def beat():
        while not done.wait(every):
            log.info("  ... still compiling %s (%.0f s)", name, time.perf_counter() - began)
    thread = threading.Thread(target=beat, daemon=True)
    thread.start()
    try:
        yield
    finally:
        done.set()
        thread.join()


def warm_up(kernels=ENTRY_POINTS) -> float:
    """Compile (or load from numba's cache) the entry points ``kernels`` (default: all); seconds taken.

    Call it once before starting worker processes: they then load machine code instead of each
    compiling it (``run_sweep`` does, with the kernels its study needs: ``STUDY_KERNELS`` or the
    study module's ``KERNELS``).
    """
    start = time.perf_counter()
    kern, info = load_kernels(kernels)
    exercise(kern, [name for name in kernels if name not in info["compiled"]])  # loaded: bind them here
    return time.perf_counter() - start


@lru_cache(maxsize=1)
def _dop853_tableau():
    """scipy's DOP853 tableau module, loaded from its file alone: importing it as
    ``scipy.integrate._ivp.dop853_coefficients`` runs ``scipy.integrate``'s ``__init__`` (scipy.special,
    sparse, optimize...), ~1 s of every worker's start for a module of constants (issue 26)."""
    import importlib.util

    spec = importlib.util.find_spec("scipy")
    for root in spec.submodule_search_locations or ():
        path = Path(root) / "integrate" / "_ivp" / "dop853_coefficients.py"
        if path.is_file():
            tableau = importlib.util.spec_from_file_location("_arcstudy_dop853_coefficients", path)
            module = importlib.util.module_from_spec(tableau)
            tableau.loader.exec_module(module)
            return module
    from scipy.integrate._ivp import dop853_coefficients  # another layout: the ordinary import

    return dop853_coefficients


def dop853_arrays():
    """(A, B, C, E3, E5) of DOP853, from scipy's tableau, as contiguous float arrays."""
    import numpy as np

    dop = _dop853_tableau()
    n = dop.N_STAGES
    return (np.ascontiguousarray(dop.A[:n, :n], float), np.ascontiguousarray(dop.B, float),
            np.ascontiguousarray(dop.C[:n], float), np.ascontiguousarray(dop.E3, float),
            np.ascontiguousarray(dop.E5, float))
