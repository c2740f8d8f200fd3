"""Where the runs of a sweep execute: in this process, on the local cores, or on Dask.

Three backends run the same :func:`~flagellum.sweep.worker.perform` on the same tasks:

* ``serial`` -- one after the other in this process (for debugging, and the reference
  of the equality tests);
* ``local`` -- one worker process per core (``spawn``ed, each running one run at a
  time); a worker that dies (killed, out of memory) is replaced and its run redone from
  its file, up to :data:`MAX_ATTEMPTS` times; the workers die with this process
  (``PR_SET_PDEATHSIG`` on Linux, a watchdog thread as well), so a killed sweep leaves no
  orphan writing files;
* ``dask`` -- tasks on a running ``distributed`` scheduler (``--scheduler ADDRESS``,
  e.g. a ``dask-jobqueue`` SLURM or PBS cluster, or a ``LocalCluster``); Dask replaces
  a dead worker and reruns its task itself (``distributed.scheduler.allowed-failures``).

Each backend calls ``started(key)`` when a run is handed to a worker (Dask: ``running``
with the set of runs its workers are processing) and ``finished(key, record, kept)``
when it ends (``kept``: the record is on disk; False
for a run given up after its worker died too often, which the next invocation retries).
"""

from __future__ import annotations

import contextlib
import os
import signal
from collections import Counter, deque
from collections.abc import Callable
from typing import Any

from flagellum.sweep.worker import RunTask, perform

#: times a run is handed to a fresh worker after its worker died, before giving up
MAX_ATTEMPTS = 3
#: Dask task keys are this and the run key
_PREFIX = "flagellum-run-"

Started = Callable[[str], None]
Finished = Callable[[str, dict, bool], None]


def default_workers() -> int:
    """Cores this process may use (``os.sched_getaffinity``), at least 1."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


def _given_up(task: RunTask, why: str) -> dict[str, Any]:
    return {"key": task.key, "status": "failed", "reason": why, "run_file": "",
            "run_status": None, "seconds": None, "skip_cycles": task.skip_cycles,
            "growth_per_beat": None, "growth_trend": None, "summary": {}}


def run_serial(tasks: list[RunTask], started: Started, finished: Finished) -> None:
    """Run the tasks one by one in this process."""
    for task in tasks:
        started(task.key)
        finished(task.key, perform(task), True)


def _die_with_parent() -> None:
    """Worker initializer: end this worker when the sweep process dies.

    On Linux the kernel kills it at once (``PR_SET_PDEATHSIG``); elsewhere, and as a
    fallback, a watchdog thread ends it within a second of its parent's death (an
    orphaned pool worker would otherwise wait forever on its task queue).
    """
    import threading
    import time

    parent = os.getppid()
    with contextlib.suppress(OSError, AttributeError):
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, int(signal.SIGKILL))  # PR_SET_PDEATHSIG = 1

    def _watch() -> None:
        while os.getppid() == parent:
            time.sleep(1.0)
        os._exit(1)

    threading.Thread(target=_watch, name="die-with-sweep", daemon=True).start()


def run_local(tasks: list[RunTask], workers: int, started: Started,
              finished: Finished) -> None:
    """Run the tasks on ``workers`` local processes, one run per process at a time.

    Raises
    ------
    KeyboardInterrupt
        After asking the workers to save their runs (SIGTERM: each commits its file).
    """
    import multiprocessing
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
    from concurrent.futures.process import BrokenProcessPool

    ctx = multiprocessing.get_context("spawn")
    queue = deque(tasks)
    attempts: Counter[str] = Counter()
    while queue:
        size = min(workers, len(queue))
        pool = ProcessPoolExecutor(max_workers=size, mp_context=ctx,
                                   initializer=_die_with_parent)
        in_flight: dict[Any, RunTask] = {}
        broken = False
        try:
            while (queue and not broken) or in_flight:
                while queue and not broken and len(in_flight) < size:
                    task = queue.popleft()
                    in_flight[pool.submit(perform, task)] = task
                    started(task.key)
                done, _ = wait(list(in_flight), return_when=FIRST_COMPLETED)
                for fut in done:
                    task = in_flight.pop(fut)
                    try:
                        record = fut.result()
                    except BrokenProcessPool:
                        broken = True
                        attempts[task.key] += 1
                        if attempts[task.key] >= MAX_ATTEMPTS:
                            finished(task.key, _given_up(
                                task, f"its worker process died {MAX_ATTEMPTS} times "
                                "(killed, or out of memory?)"), False)
                        else:
                            queue.appendleft(task)
                    else:
                        finished(task.key, record, True)
        except KeyboardInterrupt:
            for proc in list(getattr(pool, "_processes", {}).values()):
                with contextlib.suppress(OSError):
                    proc.terminate()  # SIGTERM: the simulator commits, then stops
            pool.shutdown(wait=True, cancel_futures=True)
            raise
        pool.shutdown(wait=True)


def run_dask(tasks: list[RunTask], scheduler: Any, running: Callable[[set[str]], None],
             finished: Finished) -> None:
    """Run the tasks through a Dask ``distributed`` scheduler.

    Parameters
    ----------
    scheduler : str or distributed.Client or cluster
        The scheduler's address (``tcp://host:8786``), a client, or a cluster object
        (``LocalCluster``, ``SLURMCluster`` ...).
    running : callable
        Called with the keys of the runs that Dask's workers are processing now, after
        the submission and after each run (instead of ``started``: a submitted task may
        wait in the scheduler's queue).
    """
    from distributed import Client, as_completed
    from distributed.scheduler import KilledWorker

    if isinstance(scheduler, Client):
        client, own = scheduler, False
    else:
        client, own = Client(scheduler), True
    try:
        futures = [(client.submit(perform, task, key=_PREFIX + task.key, pure=False), task)
                   for task in tasks]
        by_key = {fut.key: task for fut, task in futures}

        def _running() -> None:
            with contextlib.suppress(Exception):  # a display only: never stop the sweep
                keys = {k for ks in client.processing().values() for k in ks}
                running({str(k)[len(_PREFIX):] for k in keys if str(k).startswith(_PREFIX)})

        _running()
        for fut in as_completed([f for f, _ in futures]):
            task = by_key[fut.key]
            try:
                record = fut.result()
            except KilledWorker as exc:
                finished(task.key, _given_up(task, f"its Dask worker died too often ({exc})"),
                         False)
            except Exception as exc:  # noqa: BLE001 - e.g. flagellum missing on a worker
                finished(task.key, _given_up(task, f"Dask error: {type(exc).__name__}: {exc}"),
                         False)
            else:
                finished(task.key, record, True)
            fut.release()
            _running()
    finally:
        if own:
            client.close()

