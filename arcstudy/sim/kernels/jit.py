"""The decorator of every compiled kernel.

numba's cache keys machine code on the time stamp of one source file and does not notice when a
callee in another file changes (numba issue "cache invalidation doesn't consider dependencies").
So every kernel of the engine caches in one directory keyed by a hash of all the engine's sources,
the generated model, the constants of ``layout`` and the numba version
(``sim.compile.numba_cache_dir``): a change anywhere gives a new directory, and numba never hands
back machine code built from other sources. numba's locator reads ``numba.config.CACHE_DIR`` when a
function is decorated; it is set for the decoration only, so other numba users keep their cache.
"""

import numba
from numba import njit

from ..compile import numba_cache_dir

#: numba options of every kernel. numpy's error model: a division by zero gives inf/NaN (and the
#: integration then fails as data) instead of raising ZeroDivisionError out of the simulator. No
#: fast-math: it was measured to gain 3 % and would change results at round-off.
JIT_OPTIONS = {"cache": True, "error_model": "numpy"}


def kernel(function):
    """``function`` compiled in nopython mode (lazily, on its first call) and cached on disk in the
    engine's keyed cache directory."""
    previous = numba.config.CACHE_DIR
    numba.config.CACHE_DIR = str(numba_cache_dir())
    try:
        return njit(**JIT_OPTIONS)(function)
    finally:
        numba.config.CACHE_DIR = previous
