"""One run of a sweep, start to record: simulate (fresh or resumed), analyse, record.

:func:`perform` is what a worker process (local or Dask) executes for one point. It is
idempotent: called again on the same task it finds what is already on disk and does
only what is missing, so a run interrupted at any moment (SIGKILL included) is resumed,
a finished one is not touched, and two workers never write the same run (an exclusive
lock per run key). The simulator is called fresh only on a path that does not exist
yet, and with ``resume`` on an existing one: nothing relies on overwriting a file.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from flagellum.blas_threads import one_blas_thread
from flagellum.stops import stop_reason
from flagellum.store import (
    KEPT_FROM_ATTR,
    RunFileError,
    finish_run,
    is_final,
    keep_window,
    read_run,
    remove_run,
    run_attributes,
    run_exists,
    run_source,
    run_status,
)
from flagellum.store.atomic import write_text_atomically

#: analysis report entries that are not one number or word per run
_NOT_SUMMARY = {"source", "classification"}


@dataclass(frozen=True)
class RunTask:
    """Everything a worker needs for one point (picklable, no open files).

    Attributes
    ----------
    key : str
        Run key (:mod:`flagellum.sweep.keys`).
    config_toml : str or None
        The resolved configuration as TOML; None for an invalid point.
    error : str or None
        Why the point's settings are invalid.
    catalogue : str
        The catalogue directory (absolute path).
    skip_cycles : float
        Transient discarded by the analysis (beat cycles).
    stability : dict or None
        The sweep's ``[stability]`` settings: the point is then the linear stability of
        its planar beat (no run file); None: a simulation.
    keep : str
        What is kept of the run once it is analysed
        (:data:`flagellum.sweep.spec.KEEP_CHOICES`).
    """

    key: str
    config_toml: str | None
    error: str | None
    catalogue: str
    skip_cycles: float
    stability: dict[str, Any] | None = None
    keep: str = "analysed"


def run_path(catalogue: str | os.PathLike[str], key: str) -> Path:
    """The trajectory file of a run: ``CATALOGUE/runs/KEY.nc`` (a run in progress, or
    cut by a kill, is the folder ``KEY.nc.partial`` until it ends)."""
    return Path(catalogue) / "runs" / f"{key}.nc"


def record_path(catalogue: str | os.PathLike[str], key: str) -> Path:
    """The record (status, timing, analysis) of a run: ``CATALOGUE/runs/KEY.json``."""
    return Path(catalogue) / "runs" / f"{key}.json"


def read_record(catalogue: str | os.PathLike[str], key: str) -> dict | None:
    """A run's record, or None when there is none (or it cannot be read)."""
    try:
        return json.loads(record_path(catalogue, key).read_text())
    except (OSError, ValueError):
        return None


@contextlib.contextmanager
def _run_lock(catalogue: str, key: str) -> Iterator[None]:
    """Hold the exclusive lock of one run (blocks while another process holds it)."""
    locks = Path(catalogue) / ".locks"
    locks.mkdir(parents=True, exist_ok=True)
    with open(locks / key, "a") as fh:
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh.fileno(), fcntl.LOCK_UN)


def summary(report: dict) -> dict[str, Any]:
    """The one-value-per-run entries of an ``analyze`` report, for the table.

    Parameters
    ----------
    report : dict
        :meth:`flagellum.analysis.BeatReport.to_dict` output.

    Returns
    -------
    dict
        Every entry that is a number, a string, a boolean or None, under its report
        name, and the first two POD variances as ``pod_variance_1``, ``pod_variance_2``.
    """
    out: dict[str, Any] = {}
    for name, value in report.items():
        if name in _NOT_SUMMARY:
            continue
        if value is None or isinstance(value, bool | int | float | str):
            out[name] = value
    pod = report.get("pod_variance") or []
    for i in range(2):
        out[f"pod_variance_{i + 1}"] = float(pod[i]) if i < len(pod) else None
    return out


def _simulate(cfg, path: Path) -> tuple[str, bool]:
    """Bring the run at ``path`` to its end (its one file): its final status, and whether
    it resumed."""
    from flagellum.simulation import ResumeError, run

    status = run_status(path) if run_exists(path) else None
    if run_exists(path) and status is None:  # unreadable: a run no commit ever completed
        remove_run(path)
    if is_final(status):
        finish_run(path)  # a run killed as it was being made one file: finish that
        return status, False
    if run_exists(path):
        try:
            return run(cfg, path, resume=True).status, True
        except ResumeError:  # no usable checkpoint: nothing saved worth keeping
            remove_run(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    return run(cfg, path).status, False


def _growth(cfg, arrays: dict[str, np.ndarray]) -> dict[str, Any]:
    from flagellum.analysis.growth import out_of_plane_growth

    if cfg.output.per_beat is None:
        return {"growth_per_beat": None, "growth_trend": "needs [output] per_beat"}
    position = np.asarray(arrays["position"], dtype=float)
    g = out_of_plane_growth(position, cfg.length, int(cfg.output.per_beat))
    return {"growth_per_beat": g["growth_per_beat"], "growth_trend": g["growth_trend"]}


def analysis_skip_cycles(cfg, stop: str | None, end_time: float, skip_cycles: float) -> float:
    """The transient the analysis of a run discards (beat cycles).

    The sweep's ``skip_cycles``, except for a run ended by the periodic stop (``[time]
    periodic_beats``) before it: its last ``periodic_beats`` beats, over which the stop
    saw it repeat itself, are analysed (what the rest of the run would have repeated).

    Parameters
    ----------
    cfg : SimulationConfig
        The run's configuration.
    stop : str or None
        :func:`flagellum.stops.stop_reason` of its status.
    end_time : float
        Time of its last frame.
    skip_cycles : float
        The sweep's transient (beat cycles).

    Returns
    -------
    float
        Beat cycles to skip.
    """
    if stop != "periodic" or cfg.beat_period is None or cfg.time.periodic_beats is None:
        return skip_cycles
    cycles = end_time / cfg.beat_period
    return min(skip_cycles, max(0.0, round(cycles - cfg.time.periodic_beats, 9)))


def perform(task: RunTask) -> dict[str, Any]:
    """Bring one point of a sweep to its record and return the record.

    Parameters
    ----------
    task : RunTask
        The point.

    Returns
    -------
    dict
        The record, as written to ``CATALOGUE/runs/KEY.json``: ``key``, ``status``
        (``done`` or ``failed``), ``reason`` (why it failed, else None), ``stop``
        (``"settled"`` for a run ended by ``[time] settle_beats`` and ``"periodic"`` for
        one ended by ``[time] periodic_beats``, which are done, ``"wall"`` for the 2a
        wall-contact stop, which is failed, else None), ``run_file``
        (relative to the catalogue; empty when there is none), ``run_status`` (the
        file's status), ``seconds`` and ``cpu_seconds`` (wall and CPU time of this call:
        of the last part only for a resumed run), ``resumed`` (whether this call
        continued an interrupted run file), ``skip_cycles``,
        ``growth_per_beat``, ``growth_trend``, ``analysis_skip_cycles`` (the transient the
        analysis discarded: :func:`analysis_skip_cycles`), ``summary`` (:func:`summary`)
        and, for a point done, ``kept`` (what is kept of its run, the task's ``keep``;
        ``run_file`` is empty for ``"record"``). For a
        stability task (:attr:`RunTask.stability`) no run file and an empty summary, and
        ``stability``: the dictionary of :func:`flagellum.stability.stability_point`.

    Notes
    -----
    A run that fails for a physical or numerical reason (no convergence, wall contact)
    or a bad setting is recorded as ``failed`` with its reason; so is an error of the
    analysis. Only an interruption (KeyboardInterrupt) leaves no record.
    """
    start, cpu = time.perf_counter(), time.thread_time()
    # BLAS on one thread (flagellum.blas_threads): the record is then bitwise the same
    # whether made serially, on local processes or on Dask threads
    one_blas_thread()
    with _run_lock(task.catalogue, task.key):
        old = read_record(task.catalogue, task.key)
        if old is not None and old.get("skip_cycles") == task.skip_cycles:
            return old
        record = _record(task, old)
        record["seconds"] = round(time.perf_counter() - start, 3)
        record["cpu_seconds"] = round(time.thread_time() - cpu, 3)
        path = record_path(task.catalogue, task.key)
        path.parent.mkdir(parents=True, exist_ok=True)
        write_text_atomically(path, json.dumps(record, indent=1, allow_nan=True) + "\n")
        return record


def _record(task: RunTask, old: dict | None = None) -> dict[str, Any]:
    from flagellum.analysis import beat_report
    from flagellum.config import ConfigError, config_from_toml

    record: dict[str, Any] = {"key": task.key, "status": "failed", "reason": task.error,
                              "run_file": "", "run_status": None, "seconds": None,
                              "skip_cycles": task.skip_cycles, "growth_per_beat": None,
                              "growth_trend": None, "resumed": False, "stop": None,
                              "summary": {}}
    if task.config_toml is None:
        return record
    if task.stability is not None:
        return _stability_record(task, record)
    path = run_path(task.catalogue, task.key)
    try:
        cfg = config_from_toml(task.config_toml)
        _drop_reduced(cfg, path, task.skip_cycles)
        status, record["resumed"] = _simulate(cfg, path)
    except ConfigError as exc:  # e.g. an unusable [initial] start_from
        record["reason"] = f"bad setting: {exc}"
        return record
    except (KeyboardInterrupt, SystemExit):
        raise
    except Exception as exc:  # noqa: BLE001 - a crash of one run must not stop the others
        record["reason"] = f"simulation error: {type(exc).__name__}: {exc}"
        if run_exists(path):  # the file, or the folder of the run it left in progress
            record["run_file"] = str(run_source(path).relative_to(task.catalogue))
        return record
    record["run_file"] = str(path.relative_to(task.catalogue))
    record["run_status"] = status
    record["stop"] = stop_reason(status)
    if status != "completed" and record["stop"] not in ("settled", "periodic"):
        record["reason"] = status
        return record
    try:
        arrays, attrs = read_run(path)
        reduced = attrs.get(KEPT_FROM_ATTR)
        if reduced is None:
            record.update(_growth(cfg, arrays))
        else:  # the early beats are gone: the growth is the record's that saw them
            for name in ("growth_per_beat", "growth_trend"):
                record[name] = (old or {}).get(name)
        skip = analysis_skip_cycles(cfg, record["stop"], float(arrays["time"][-1]),
                                    task.skip_cycles)
        record["analysis_skip_cycles"] = skip
        # the analysis counts cycles from the file's first frame
        in_file = skip if reduced is None else \
            max(0.0, round(skip - float(reduced) / cfg.beat_period, 9))
        report = beat_report(str(path), skip_cycles=in_file).to_dict()
        report["skip_cycles"] = skip  # counted from the run's start, as the sweep counts
        record["summary"] = summary(report)
    except (KeyboardInterrupt, SystemExit):
        raise
    except Exception as exc:  # noqa: BLE001
        record["reason"] = f"analysis error: {type(exc).__name__}: {exc}"
        return record
    record["status"] = "done"
    record["kept"] = _keep(task, path, float(report["time_start"]), skip)
    if task.keep == "record":
        record["run_file"] = ""
    return record


def _keep(task: RunTask, path: Path, first_time: float, skip: float) -> str:
    """Keep what the task asks of its analysed run file; say what was kept."""
    if task.keep == "full":
        return "full"
    if task.keep == "record":
        remove_run(path)
        return "record"
    if run_attributes(path).get(KEPT_FROM_ATTR) is None:
        keep_window(path, first_time,
                    f"analysed window (from {skip:g} beat cycles, sweep skip_cycles = "
                    f"{task.skip_cycles:g}), single precision")
    return "analysed"


def _drop_reduced(cfg, path: Path, skip_cycles: float) -> None:
    """Remove a reduced run file (:func:`flagellum.store.keep_window`) whose frames start
    after the window ``skip_cycles`` asks for: the point is then simulated again. (A window
    that starts later is analysed from the reduced file.)"""
    if not path.is_file():
        return
    try:
        attrs = run_attributes(path)
    except RunFileError:
        return
    kept_from = attrs.get(KEPT_FROM_ATTR)
    if kept_from is None or cfg.beat_period is None:
        return
    end = float(read_run(path)[0]["time"][-1])
    wanted = analysis_skip_cycles(cfg, stop_reason(str(attrs.get("status", ""))),
                                  end, skip_cycles) * cfg.beat_period
    if wanted < float(kept_from) * (1 - 1e-9) - 1e-300:
        remove_run(path)


def _stability_record(task: RunTask, record: dict[str, Any]) -> dict[str, Any]:
    """Complete ``record`` with the linear stability of the task's planar beat."""
    from flagellum.config import ConfigError, config_from_toml
    from flagellum.stability import stability_point

    try:
        cfg = config_from_toml(task.config_toml)
        record["stability"] = stability_point(cfg, **task.stability)
    except ConfigError as exc:  # a point the planar model cannot take (a wall, S = 0)
        record["reason"] = f"bad setting: {exc}"
        return record
    except (KeyboardInterrupt, SystemExit):
        raise
    except Exception as exc:  # noqa: BLE001 - a crash of one point must not stop the others
        record["reason"] = f"stability error: {type(exc).__name__}: {exc}"
        return record
    record["status"] = "done"
    return record
