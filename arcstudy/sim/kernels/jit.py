"""The decorator of every compiled kernel.

numba's cache keys machine code on the time stamp of one source file and does not notice when a
callee in another file changes (numba issue "cache invalidation doesn't consider dependencies").
So every kernel of the engine caches in one directory keyed by a hash of all the engine's sources,
the generated model, the constants of ``layout`` and the numba version
(``sim.compile.numba_cache_dir``): a change anywhere gives a new directory, and numba never hands
back machine code built from other sources (D302).
"""

from ..compile import njit_cached_in, numba_cache_dir

#: numba options of every kernel. numpy's error model: a division by zero gives inf/NaN (and the
#: integration then fails as data) instead of raising ZeroDivisionError out of the simulator. No
#: fast-math: it was measured to gain 3 % and would change results at round-off.
JIT_OPTIONS = {"error_model": "numpy"}

#: ``@kernel``: nopython, compiled on first call, cached in the keyed directory.
kernel = njit_cached_in(numba_cache_dir(), **JIT_OPTIONS)
#: ``@adapter``: the same, inlined into its callers by numba (``inline="always"``): the one-line
#: adapters of the biped's closed loop and events to ``dop853.integrator``'s signatures, so that
#: they add no call per right-hand side.
adapter = njit_cached_in(numba_cache_dir(), inline="always", **JIT_OPTIONS)
