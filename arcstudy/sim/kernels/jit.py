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
#: they add no call per right-hand side, and the few-line pieces of the closed loop and the ground
#: reaction that run at every evaluation (a call that passes arrays costs them ~10 %, D370).
adapter = njit_cached_in(numba_cache_dir(), inline="always", **JIT_OPTIONS)
#: ``@leaf``: a kernel that allocates nothing and returns no array (it reads and writes the arrays
#: it is handed), compiled without numba's reference counting (``_nrt=False``). With it, every
#: array argument bound and every row view taken (``K[s]``) costs an out-of-line atomic increment
#: and decrement: 24 % of a simulated step's compiled time in a profile, more than the step's sines and
#: cosines (D370). A leaf calls only leaves, adapters and kernels that return no array; numba
#: refuses to compile one that allocates.
leaf = njit_cached_in(numba_cache_dir(), _nrt=False, **JIT_OPTIONS)
