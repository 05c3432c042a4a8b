"""One BLAS thread while points run, so that no result depends on how many there are.

OpenBLAS splits a matrix product or a reduction over its threads, and the partial sums then add up
in another order: with 2 threads instead of 1 the optimize study's SLSQP iterates took another
path (36 against 66 iterations, the optimum differing in the 4th significant digit of its MFPT).
A sweep run in-process (``--workers 1``) had the machine's thread count, loky's workers one
thread each (joblib limits them to cores / workers), a dask worker the machine's again. Points
are small and run in parallel processes, so a second BLAS thread buys nothing anyway.
"""

from __future__ import annotations

from contextlib import AbstractContextManager

_controller = None


def one_blas_thread() -> AbstractContextManager:
    """A context in which every loaded BLAS (numpy's and scipy's OpenBLAS) uses one thread.

    The libraries are found once per process (~40 ms); entering the context then costs ~0.1 ms.
    """
    global _controller
    if _controller is None:
        import scipy.linalg  # noqa: F401 -- loads scipy's own OpenBLAS, so that it is limited too
        from threadpoolctl import ThreadpoolController

        _controller = ThreadpoolController()
    return _controller.limit(limits=1, user_api="blas")
