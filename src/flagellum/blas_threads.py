"""BLAS on one thread, for the whole process, so that results never depend on the executor.

The simulator's dense algebra is on (6N, 6N) matrices, for which BLAS threads only cost
time, and sweeps run one simulation per core. And the last digits of an LU factorisation
or an eigenvalue problem depend on how many threads BLAS splits it over, so a result is
reproducible only when that count is the same every time.

A limit that is set and then restored around each task is not enough. Two tasks on the
threads of one process (a Dask worker's) share the process-wide setting, and the first
to finish restores it while the second still computes. Worse, with the OpenBLAS that
numpy and scipy ship, a limit set from a worker thread after the main thread has set and
restored one is not honoured in that thread: its LU factorisations then round as the
two-thread ones do (measured: scipy's ``lu_factor`` of a 51 × 51 block, last digits
changed). So :func:`one_blas_thread` sets one thread for the process the first time the
package computes, and leaves it so; a user who wants threaded BLAS back for other work
calls ``threadpoolctl.threadpool_limits(None)`` after the run.
"""

from __future__ import annotations

import threading

from threadpoolctl import threadpool_info, threadpool_limits

__all__ = ["one_blas_thread"]

_lock = threading.Lock()


def _blas_threads() -> set[int]:
    """The thread counts of every BLAS library loaded in this process now."""
    return {int(lib["num_threads"]) for lib in threadpool_info() if lib["user_api"] == "blas"}


def one_blas_thread() -> None:
    """Limit every BLAS library loaded in this process to one thread, and leave it so.

    Idempotent and thread-safe (about 1 ms: the loaded libraries are looked up each call,
    so one loaded since the last call, scipy's own OpenBLAS, say, is limited too). Called
    at the start of a run, a stability point, a benchmark and a sweep task.
    """
    with _lock:
        if _blas_threads() - {1}:
            threadpool_limits(limits=1, user_api="blas")
