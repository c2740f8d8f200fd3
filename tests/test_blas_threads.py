"""BLAS on one thread for the whole process: results never depend on the calling thread."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap

from threadpoolctl import threadpool_info

from flagellum.blas_threads import one_blas_thread

#: run in a fresh process (nothing has limited BLAS there yet): thirty LU solves of a
#: 51 × 51 system with 17 right-hand sides (the size of a Floquet Radau block), whose last
#: digits depend on BLAS's thread count; the reference is made on one thread in the main
#: thread, then one worker thread and two at once each call the package's guard
SCRIPT = textwrap.dedent("""
    import threading
    import numpy as np
    from scipy.linalg import lu_factor, lu_solve
    from threadpoolctl import threadpool_limits
    from flagellum.blas_threads import one_blas_thread

    def solves(guard):
        if guard:
            one_blas_thread()
        rng = np.random.default_rng(0)
        a, x = rng.standard_normal((51, 51)), rng.standard_normal((51, 17))
        for _ in range(30):
            x = lu_solve(lu_factor(a), x)
            x /= np.abs(x).max()
        return x

    with threadpool_limits(limits=1, user_api="blas"):
        reference = solves(False)
    results = []
    for count in (1, 2):
        threads = [threading.Thread(target=lambda: results.append(solves(True)))
                   for _ in range(count)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    results.append(solves(True))
    print(sum(np.array_equal(r, reference) for r in results), len(results))
""")


def test_every_blas_library_is_left_on_one_thread():
    one_blas_thread()
    assert {lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas"} == {1}


def test_worker_threads_give_the_one_thread_digits():
    """A worker thread's solves, alone or beside another, equal the main thread's on one
    BLAS thread, bit for bit (without the guard they round as the two-thread ones do)."""
    out = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True,
                         check=True, env=_env())
    same, total = map(int, out.stdout.split())
    assert (same, total) == (4, 4)


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env.pop("OPENBLAS_NUM_THREADS", None)  # BLAS's own default thread count
    env.pop("OMP_NUM_THREADS", None)
    return env
