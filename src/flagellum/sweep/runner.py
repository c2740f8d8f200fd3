"""A sweep from start to table: plan the runs, execute what is missing, keep the table.

>>> from flagellum.sweep import load_sweep, run_sweep     # doctest: +SKIP
>>> result = run_sweep(load_sweep("examples/sweeps/fig4.12-k4pi.toml"))   # doctest: +SKIP
>>> result.counts                                         # doctest: +SKIP
{'done': 209, 'failed': 0, 'running': 0, 'pending': 0}
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from flagellum.blas_threads import one_blas_thread
from flagellum.store import remove_run
from flagellum.sweep.catalogue import build_table, counts, write_spec, write_table
from flagellum.sweep.execute import default_workers, run_dask, run_local, run_serial
from flagellum.sweep.progress import SweepProgress
from flagellum.sweep.spec import Point, Sweep
from flagellum.sweep.worker import RunTask, read_record, record_path, run_path


class CatalogueError(OSError):
    """The catalogue directory cannot be created or written."""


@dataclass
class SweepResult:
    """Outcome of :func:`run_sweep`.

    Attributes
    ----------
    table : Path
        ``CATALOGUE/runs.csv``.
    counts : dict
        Rows per status (``done``, ``failed``, ``running``, ``pending``).
    executed : int
        Runs handed to a worker by this invocation.
    rows : list of dict
        The table's rows.
    """

    table: Path
    counts: dict[str, int]
    executed: int
    rows: list[dict[str, Any]]


def label(point: Point) -> str:
    """``driving.S=9 driving.A=10`` for messages."""
    return " ".join(f"{k}={json.dumps(v)}" for k, v in point.values.items()) or point.key


def plan(sweep: Sweep, points: list[Point], retry_failed: bool = False) -> list[RunTask]:
    """The tasks of the points that have no up-to-date record (one per run key).

    With ``retry_failed`` the records and run files of failed points are deleted first,
    so those runs start again from the beginning.
    """
    tasks, seen = [], set()
    for p in points:
        if p.key in seen:
            continue
        seen.add(p.key)
        rec = read_record(sweep.catalogue, p.key)
        if rec is not None and retry_failed and rec["status"] == "failed":
            record_path(sweep.catalogue, p.key).unlink(missing_ok=True)
            remove_run(run_path(sweep.catalogue, p.key))
            rec = None
        if rec is not None and rec.get("skip_cycles") == sweep.skip_cycles:
            continue
        toml = p.config.to_toml() if p.config is not None else None
        error = None if p.error is None else f"bad setting: {p.error}"
        tasks.append(RunTask(p.key, toml, error, str(sweep.catalogue), sweep.skip_cycles,
                             sweep.stability, sweep.keep))
    return tasks


def run_sweep(sweep: Sweep, *, workers: int | None = None, serial: bool = False,
              scheduler: Any = None, retry_failed: bool = False, quiet: bool = True,
              stream: Any = None) -> SweepResult:
    """Run every point of a sweep that is not finished yet and write its table.

    Parameters
    ----------
    sweep : Sweep
        From :func:`~flagellum.sweep.spec.load_sweep`.
    workers : int, optional
        Local worker processes (default: every core this process may use).
    serial : bool
        Run in this process, one run after another.
    scheduler : str, distributed.Client or cluster, optional
        Run through Dask ``distributed`` instead (an address such as
        ``tcp://host:8786``, a client or a cluster object).
    retry_failed : bool
        Run failed points again from the beginning (their files are deleted).
    quiet : bool
        No progress display.
    stream : file, optional
        Where the progress goes (stderr).

    Returns
    -------
    SweepResult

    Raises
    ------
    CatalogueError
        If the catalogue cannot be created or written.
    KeyboardInterrupt
        When interrupted; every saved step is kept and the table says what is done.
    """
    points = sweep.points()
    try:
        (sweep.catalogue / "runs").mkdir(parents=True, exist_ok=True)
        write_spec(sweep)
        rows = build_table(sweep, points)
        table = write_table(sweep, rows)
    except OSError as exc:
        raise CatalogueError(f"cannot write the catalogue {sweep.catalogue}: {exc}") from exc
    tasks = plan(sweep, points, retry_failed)
    # set from this (the main) thread before any executor starts: an in-process Dask
    # worker's threads then compute on one BLAS thread as the serial backend does
    one_blas_thread()
    if retry_failed:
        rows = build_table(sweep, points)
    c = counts(rows)
    progress = SweepProgress(len(points), c["done"], c["failed"], stream=stream, quiet=quiet)
    labels = {p.key: label(p) for p in points}
    given_up: dict[str, dict] = {}

    def started(key: str) -> None:
        progress.started(key)

    def finished(key: str, record: dict, kept: bool) -> None:
        if not kept:
            given_up[key] = record
        progress.finished(key, record, labels.get(key, key))
        write_table(sweep, build_table(sweep, points, progress.running, given_up))

    def running(keys: set[str]) -> None:
        progress.running_now(keys)

    invalid = [t for t in tasks if t.config_toml is None]  # recorded here, no worker needed
    tasks = [t for t in tasks if t.config_toml is not None]
    try:
        with progress:
            if invalid:
                run_serial(invalid, started, finished)
            if not tasks:
                pass
            elif scheduler is not None:
                run_dask(tasks, scheduler, running, finished)
            elif serial:
                run_serial(tasks, started, finished)
            else:
                run_local(tasks, workers or default_workers(), started, finished)
    finally:  # interrupted or not: the table says what is on disk now
        rows = build_table(sweep, points, (), given_up)
        write_table(sweep, rows)
    return SweepResult(table, counts(rows), len(tasks) + len(invalid), rows)
