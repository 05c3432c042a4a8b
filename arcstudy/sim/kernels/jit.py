"""The decorator of every compiled kernel.

numba's cache keys machine code on the time stamp of one source file and does not notice when a
callee in another file changes (numba issue "cache invalidation doesn't consider dependencies").
So every kernel of the engine caches in one directory keyed by a hash of all the engine's sources,
the generated model, the constants of ``layout`` and the numba version
(``sim.compile.numba_cache_dir``): a change anywhere gives a new directory, and numba never hands
back machine code built from other sources (D302).
"""

from ..compile import njit_cached_in, numba_cache_dir

#: ``@kernel``: nopython, numpy's error model, compiled on first call, cached in the keyed directory.
kernel = njit_cached_in(numba_cache_dir())
