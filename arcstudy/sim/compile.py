"""Load the compiled kernels of the fast integrator (numba) and keep their cache right.

The kernels are ordinary modules (``arcstudy.sim.kernels``) over the committed generated model
(``arcstudy.model.generated.biped``). numba's own cache keys machine code on one source file's time
stamp and does not notice a changed callee in another file, so every kernel caches in a directory
keyed by a hash of all the kernels' sources, the generated model, the values of
``kernels.layout`` (the outcome and contact-mode codes, the impact's tolerances: every value the
kernels take from outside the engine) and the numba version: ``numba_cache_dir()``,
``cache_dir()/fast_<key>/`` (so ``ARCSTUDY_CACHE_DIR`` moves it too). A change of any of them gives a
new directory, and numba never hands back machine code built from other sources.

Concurrent cold processes compile once: the first to take the cache's file lock
(``fast_<key>.lock``) compiles the entry points it needs (``load_kernels(kernels)``: a study's
simulations need ``run_steps`` alone, which compiles most of the others as its callees); the others
wait for the lock and load the machine code from the cache. Each compilation appends a line naming
its entry points to ``fast_<key>.compiled``, and is logged (logger ``arcstudy.cold_start``:
``run_sweep`` prints it, so a cold cache's first sweep says what it is waiting for). Importing this
module does not import numba; loading the kernels does (the reference integrator and the analytic
map never do).
"""

from __future__ import annotations

import fcntl
import hashlib
import importlib
import logging
import os
import threading
import time
from contextlib import contextmanager
from functools import lru_cache
from pathlib import Path
from types import SimpleNamespace

from .. import COLD_START_LOGGER
from ..model.codegen import cache_dir, generated_path

#: The package of the kernels, and its modules in the order of their imports.
KERNELS_DIR = Path(__file__).resolve().with_name("kernels")
KERNEL_MODULES = ("layout", "jit", "model", "biped", "dop853", "step", "impact", "run", "probe")


#: The impact's rule, whose functions the kernels compile as they are (``kernels.impact``, D310).
IMPACT_RULE = Path(__file__).resolve().parents[1] / "model" / "impact_rule.py"


def kernel_sources(directory: Path = KERNELS_DIR) -> list[Path]:
    """The files whose text the compiled machine code depends on: the kernels' modules, the impact
    rule they compile and the generated model."""
    return [*sorted(Path(directory).glob("*.py")), IMPACT_RULE, generated_path()]


def _layout_values() -> str:
    """The values of ``kernels.layout`` (constants numba freezes into the machine code), as text."""
    from .kernels import layout

    return repr(sorted((name, repr(value)) for name, value in vars(layout).items() if name.isupper()))


def sources_key(directory: Path = KERNELS_DIR) -> str:
    """A hash of ``kernel_sources(directory)``, the layout's values and the numba version."""
    h = hashlib.sha256()
    for path in kernel_sources(directory):
        h.update(path.name.encode())
        h.update(path.read_bytes())
    h.update(_layout_values().encode())
    h.update(_numba_version().encode())
    return h.hexdigest()[:16]


@lru_cache(maxsize=1)
def cache_key() -> str:
    """The key of this process's kernels (``sources_key``, computed once: ~ms, no numba)."""
    return sources_key()


def numba_cache_dir() -> Path:
    """The directory numba caches the kernels' machine code in: ``cache_dir()/fast_<key>``."""
    return cache_dir() / f"fast_{cache_key()}"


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


def njit_cached_in(directory: Path, **options):
    """A decorator: numba's nopython mode with ``options``, compiled on first call and cached in
    ``directory``. numba's locator reads ``numba.config.CACHE_DIR`` when a function is decorated:
    it is set for the decoration only, so other numba users keep their cache. The options live with
    the kernels (``kernels.jit``, ``passive_kernels``), whose files the cache keys hash. Imports numba."""
    import numba

    def decorate(function):
        previous = numba.config.CACHE_DIR
        numba.config.CACHE_DIR = str(directory)
        try:
            return numba.njit(cache=True, **options)(function)
        finally:
            numba.config.CACHE_DIR = previous
    return decorate


def _import_kernels():
    """The kernels' modules imported (nothing compiles yet), as one namespace of their public names:
    the entry points and the layout's constants (``kern.run_steps``, ``kern.S_SIZE``)."""
    names = {}
    for name in KERNEL_MODULES:
        module = importlib.import_module(f"{__package__}.kernels.{name}")
        names.update({key: value for key, value in vars(module).items()
                      if not key.startswith("_") and not isinstance(value, type(os))})
    return SimpleNamespace(**names)


def compiled_kernels(log_path: Path) -> set:
    """The entry points a cache directory's log says were compiled (their machine code is cached)."""
    try:
        lines = log_path.read_text().splitlines()
    except FileNotFoundError:
        return set()
    return {name for line in lines for name in line.partition(": ")[2].split()}


def load_kernels(kernels=STUDY_KERNELS):
    """The compiled kernels, with the entry points ``kernels`` compiled (or loaded from numba's cache).

    Under the cache's file lock: an entry point the log (``fast_<key>.compiled``) does not list is
    compiled here (``exercise``), and the log gets a line; concurrent cold processes wait and load
    it. Other entry points compile on first call.

    Returns
    -------
    namespace, dict
        The kernels (``_import_kernels``), and ``{"path", "key", "seconds", "compiled"}``: ``path``
        numba's cache directory; seconds to import and compile or load ``kernels``; ``compiled``:
        the entry points this process compiled.
    """
    key = cache_key()
    wanted = tuple(kernels)
    if key in _LOADED and set(wanted) <= _LOADED[key][1]["ready"]:
        return _LOADED[key]
    start = time.perf_counter()
    directory = cache_dir()
    directory.mkdir(parents=True, exist_ok=True)
    log_path = directory / f"fast_{key}.compiled"
    path = str(numba_cache_dir())
    compiled = []
    if key not in _LOADED and set(wanted) <= compiled_kernels(log_path):
        # All compiled already: load without the lock, which only orders writers. Two workers of a
        # sweep that start together then load at once instead of one after the other (~0.5 s of
        # CPU each; numba's cache files are written by atomic renames, safe to read meanwhile).
        module = _import_kernels()
        result = (module, {"path": path, "key": key, "seconds": time.perf_counter() - start, "compiled": [],
                           "ready": set(wanted)})
        _LOADED[key] = result
        return result
    with _locked(directory / f"fast_{key}.lock"):
        module = _LOADED[key][0] if key in _LOADED else _import_kernels()
        cold = [name for name in wanted if name not in compiled_kernels(log_path)]
        for i, name in enumerate(cold, 1):
            seconds = exercise(module, [name], announce=(i, len(cold)))
            with open(log_path, "a") as fh:  # per entry point: an interrupted warm-up keeps what it compiled
                fh.write(f"pid {os.getpid()} compiled in {seconds:.1f} s: {name}\n")
            compiled.append(name)
    ready = set(wanted) | (_LOADED[key][1]["ready"] if key in _LOADED else set())
    result = (module, {"path": path, "key": key, "seconds": time.perf_counter() - start, "compiled": compiled,
                       "ready": ready})
    _LOADED[key] = result
    return result


def is_compiled(kernels=STUDY_KERNELS) -> bool:
    """Whether the entry points ``kernels`` of the current sources and numba are compiled in the
    cache already, so that a process would load rather than compile them (~ms: the key, not the kernels)."""
    key = cache_key()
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
        carry = np.zeros(kern.C_SIZE)
        carry[kern.C_TREAD_X] = -np.inf
        kern.run_steps(x0, 1, np.zeros(0), 1e-3, 200.0, 1, 1e-6, -1.0, *model, *dop, np.zeros((0, 7)), carry)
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
