"""Writing runs: a simulation's frames appended to a folder of chunk files with an
atomic checkpoint while it runs, then consolidated into one NetCDF-4 file when it ends.

Layout (``docs/trajectory-format.md``). A run named ``RUN.nc`` is, while it is in
progress (and after a kill), the folder ``RUN.nc.partial`` (format 2) ::

    RUN.nc.partial/checkpoint.nc        root attributes, status, committed frame count
                                        and the solver checkpoint (group
                                        ``checkpoint``); replaced at every commit
    RUN.nc.partial/frames-000000.nc     frames 0 … K-1    (complete, never changed again)
    RUN.nc.partial/frames-000001.nc     frames K … 2K-1
    …
    RUN.nc.partial/frames-00000j.nc     the open chunk: the frames since the last full
                                        chunk, replaced (with more frames) at every commit

Every file is a complete NetCDF-4 file written under a temporary name and renamed onto
its own (:mod:`flagellum.store.atomic`), so no file of the folder is ever seen half
written, whatever instant a SIGKILL lands at. A commit writes the open chunk (at most
``K`` frames) and then the checkpoint: its cost, and the memory the writer holds, depend
on ``K`` (about 4 MiB of frames), not on the length of the run. The checkpoint's
``frames`` attribute is what was committed: a chunk may hold frames beyond it (written
just before a kill), which the reader ignores and a resumed run recomputes.

When the run ends (``completed``, ``stopped: …``, ``failed: …``), :func:`finish_run`
streams the folder, one chunk at a time, into the single NetCDF-4 file ``RUN.nc``
(format 3: the frames, the attributes and the checkpoint group), written under a
temporary name and renamed onto ``RUN.nc``, then removes the folder. ``--resume`` of a
finished run rebuilds the folder from the file (:func:`prepare_resume`) and appends to
it as before.

A model can declare more per-frame variables (:class:`~flagellum.store.ExtraVariables`,
the writer's ``extras``): they are written in every chunk beside the frame variables
and named in the ``extra_variables`` attribute.

Format 1 (single files, every frame and the checkpoint rewritten at each commit) and
run folders of the previous version (format 2 named ``RUN.nc``) are read by
:mod:`flagellum.store.reader`; :func:`prepare_resume` continues both.
"""

from __future__ import annotations

import contextlib
import math
import os
import re
import shutil
import time as _time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from flagellum.state import RodState
from flagellum.store.atomic import (
    TEMPORARY_SUFFIX,
    remove_temporary,
    replaced_atomically,
    sync_folder,
)
from flagellum.store.checkpoint import Checkpoint, write_checkpoint_group
from flagellum.store.errors import RunFileError
from flagellum.store.layout import (
    CHECKPOINT_FILE,
    CHUNK_GLOB,
    COMPONENTS,
    EXTRA_ATTR,
    FINAL_STATUSES,
    FOLDER_FORMAT_VERSION,
    FORMAT_VERSION,
    FRAME_VARIABLES,
    PARTIAL_SUFFIX,
    SEGMENT_ATTRS,
    WRITER_ATTRS,
    ExtraVariables,
    chunk_name,
    declared_extras,
    frames_per_chunk,
    partial_folder,
    plain_value,
    set_attributes,
)
from flagellum.store.reader import (
    folder_attributes,
    is_run_folder,
    iter_run_chunks,
    read_chunk,
    run_attributes,
)


class _Frames:
    """Frames held in memory: preallocated arrays, bounded (``capacity``) or growing."""

    def __init__(self, segments: int, capacity: int | None,
                 extras: ExtraVariables | None = None) -> None:
        self.segments = segments
        self.capacity = capacity
        self.extras = extras
        self.count = 0
        self._bind(self._allocate(capacity or 64))

    def _allocate(self, size: int) -> dict[str, np.ndarray]:
        shapes = {"segment": self.segments, **COMPONENTS}
        data = {name: np.zeros((size, *(shapes[d] for d in dims)), dtype=dtype)
                for name, (dims, dtype, _) in FRAME_VARIABLES.items()}
        if self.extras is not None:
            for name, (_, dtype, _) in self.extras.variables.items():
                data[name] = np.zeros((size, *self.extras.shape(name, self.segments)),
                                      dtype=dtype)
        return data

    def append(self, time: float, position: np.ndarray, quaternion: np.ndarray,
               iterations: int, retries: int, unconverged: int, step: int,
               extra: dict[str, np.ndarray] | None = None) -> None:
        i = self.count
        if i == self._time.shape[0]:
            if self.capacity is not None:
                raise RuntimeError("frame buffer full (the writer seals chunks before this)")
            self._grow(2 * i)
        if extra:
            for name, value in extra.items():
                self._data[name][i] = value
        self._time[i] = time
        self._position[i] = position
        self._quaternion[i] = quaternion
        self._iterations[i] = iterations
        self._retries[i] = retries
        self._unconverged[i] = unconverged
        self._step[i] = step
        self.count = i + 1

    def _grow(self, size: int) -> None:
        bigger = self._allocate(size)
        for name, arr in self._data.items():
            bigger[name][:self.count] = arr[:self.count]
        self._bind(bigger)

    def _bind(self, data: dict[str, np.ndarray]) -> None:
        self._data = data
        self._time, self._position, self._quaternion = data["time"], data["position"], \
            data["quaternion"]
        self._iterations, self._retries = data["iterations"], data["retries"]
        self._unconverged, self._step = data["unconverged"], data["step"]

    def room(self) -> int | None:
        """Frames that still fit (None: unbounded)."""
        return None if self.capacity is None else self.capacity - self.count

    def extend(self, arrays: dict[str, np.ndarray]) -> None:
        """Append consecutive frames (as many as fit)."""
        rows = len(arrays["time"])
        size = self._time.shape[0]
        if self.count + rows > size:
            if self.capacity is not None:
                raise RuntimeError("frame buffer full (the writer seals chunks before this)")
            self._grow(max(2 * size, self.count + rows))
        for name, arr in self._data.items():
            arr[self.count:self.count + rows] = arrays[name]
        self.count += rows

    def arrays(self) -> dict[str, np.ndarray]:
        return {name: arr[:self.count] for name, arr in self._data.items()}

    def clear(self) -> None:
        self.count = 0


def _write_chunk(path: Path, arrays: dict[str, np.ndarray], segments: int, first: int,
                 attrs: dict, extras: ExtraVariables | None = None) -> None:
    """Write frames (and the extra variables) as one complete NetCDF-4 file (atomically)."""
    import h5netcdf

    variables = dict(FRAME_VARIABLES)
    dimensions = {"time": len(arrays["time"]), "segment": segments, **COMPONENTS}
    if extras is not None:
        variables.update(extras.variables)
        dimensions.update(extras.dimensions)
    with replaced_atomically(path) as tmp, h5netcdf.File(tmp, "w") as f:
        f.dimensions = dimensions
        # Uncompressed: gzip saves under 20 % on float64 trajectories and costs time.
        v = f.create_variable("segment", ("segment",), data=np.arange(segments, dtype=np.int32))
        set_attributes(v, SEGMENT_ATTRS)
        for name, (dims, dtype, vattrs) in variables.items():
            v = f.create_variable(name, ("time", *dims), data=arrays[name].astype(dtype))
            set_attributes(v, dict(vattrs))
        set_attributes(f, {**attrs, "first_frame": int(first)})


class RunWriter:
    """Append a run's frames to a run folder, committing them with a checkpoint.

    Parameters
    ----------
    path : path-like or None
        The run folder (a simulation's is ``RUN.nc.partial``,
        :func:`~flagellum.store.layout.partial_folder`, consolidated into ``RUN.nc`` by
        :func:`finish_run` when the run ends); it must not exist (see
        :func:`remove_run`). None keeps every frame in memory instead (:meth:`arrays`,
        :func:`frames_dataset`).
    segments : int
        N.
    attributes : dict
        Root attributes (``docs/trajectory-format.md``); ``status``, ``format_version``,
        ``exact_positions`` (1) and the frame counts are added by the writer.
    commit_interval : float
        Minimum wall-clock seconds between two commits (:meth:`due`).
    chunk_frames : int, optional
        K, frames per chunk file (default :func:`frames_per_chunk`).
    create : bool
        Create the folder (False only for :meth:`reopen`, which continues one).
    extras : ExtraVariables, optional
        More per-frame variables, declared by the model: :meth:`add` takes each from the
        state (its attribute of the same name) and every chunk holds them.

    Notes
    -----
    Memory: at most K frames (plus the checkpoint). A commit writes the open chunk (at most
    K frames) and ``checkpoint.nc``. When K frames have been added the chunk is written and
    never touched again.
    """

    def __init__(self, path: str | os.PathLike[str] | None, segments: int, attributes: dict,
                 *, commit_interval: float = 2.0, chunk_frames: int | None = None,
                 create: bool = True, extras: ExtraVariables | None = None) -> None:
        self.path = None if path is None else Path(path)
        self.segments = int(segments)
        self.extras = extras if extras is not None and extras.variables else None
        self.attributes = {**attributes, "format_version": FOLDER_FORMAT_VERSION,
                           "exact_positions": 1}
        if self.extras is not None:
            self.attributes[EXTRA_ATTR] = self.extras.declaration
        self.commit_interval = float(commit_interval)
        extra_bytes = 0 if self.extras is None else self.extras.frame_bytes(self.segments)
        self.chunk_frames = int(chunk_frames or frames_per_chunk(segments, extra_bytes))
        self._sealed = 0  # full chunk files on disk
        self._open = _Frames(segments, None if path is None else self.chunk_frames, self.extras)
        self._written = 0  # frames of the open chunk already in its file
        self._committed = 0
        self._last_commit = -math.inf
        self._last_cost = 0.0
        if self.path is not None and create:
            self.path.mkdir()

    @classmethod
    def reopen(cls, path: str | os.PathLike[str], checkpoint_frames: int, *,
               commit_interval: float = 2.0, extras: ExtraVariables | None = None
               ) -> RunWriter:
        """Continue appending to the run at ``path`` after its committed frames.

        Parameters
        ----------
        path : path-like
            A run folder (continued where it is), or a run's file ``RUN.nc`` (format 3 or
            1): its in-progress folder ``RUN.nc.partial`` is continued, built first from
            the file where there is none (:func:`prepare_resume`; the file is left as it
            is until :func:`finish_run` replaces it).
        checkpoint_frames : int
            The checkpoint's frame count (:attr:`Checkpoint.frames`).
        commit_interval : float
            As for the constructor.
        extras : ExtraVariables, optional
            As for the constructor: the ones the run was written with.

        Returns
        -------
        RunWriter
            Holding the open chunk's committed frames; chunk files beyond them (written
            after the last commit) and temporary files of a killed writer are removed.
        """
        path = Path(path)
        if not path.is_dir():
            path = prepare_resume(path)
        attrs = folder_attributes(path)
        frames = int(attrs["frames"])
        if frames != checkpoint_frames:
            raise RunFileError(f"cannot resume {path}: its checkpoint does not match its frames")
        declared = str(attrs.get(EXTRA_ATTR) or "")
        given = "" if extras is None else extras.declaration
        if declared != given:
            raise RunFileError(f"cannot resume {path}: it was written with the extra "
                               f"variables {declared or 'none'!r}, not {given or 'none'!r}")
        base = {k: v for k, v in attrs.items() if k not in WRITER_ATTRS}
        writer = cls(path, int(attrs["segments"]), base, commit_interval=commit_interval,
                     chunk_frames=int(attrs["frames_per_chunk"]), create=False,
                     extras=extras)
        k = writer.chunk_frames
        writer._sealed, rows = divmod(frames, k)
        for partial in path.glob(f".*{TEMPORARY_SUFFIX}"):  # left by a process killed mid-write
            partial.unlink()
        for extra in sorted(path.glob(CHUNK_GLOB)):
            index = int(extra.stem.split("-")[1])
            if index > writer._sealed or (index == writer._sealed and rows == 0):
                extra.unlink()
        if rows:
            names = [*FRAME_VARIABLES, *(extras.variables if extras is not None else ())]
            arrays = read_chunk(path / chunk_name(writer._sealed), rows, names)
            writer._open.extend(arrays)
            writer._write_open()  # drop frames past the checkpoint from the file too
        writer._committed = frames
        writer._last_commit = _time.monotonic()
        return writer

    @property
    def frames(self) -> int:
        """Number of frames added (committed or not)."""
        return self._sealed * self.chunk_frames + self._open.count

    def add(self, state: RodState, iterations: int, retries: int, unconverged: int = 0) -> None:
        """Add the frame of ``state`` (``unconverged``: steps accepted unconverged since the
        previous frame), with its extra variables (the writer's ``extras``, attributes of
        ``state``). A chunk that fills up is written at once (not yet committed)."""
        extra = None if self.extras is None else self.extras.values(state)
        self._open.append(state.time, state.positions, state.quaternions, iterations, retries,
                          unconverged, state.step, extra)
        if self._open.count == self.chunk_frames:
            self._seal_if_full()

    def add_frames(self, arrays: dict[str, np.ndarray]) -> None:
        """Add consecutive frames given as arrays (:data:`FRAME_VARIABLES` and the extra
        variables, ``time`` first axis); full chunks are written as they fill."""
        total, start = len(arrays["time"]), 0
        while start < total:
            room = self._open.room()
            stop = total if room is None else min(total, start + room)
            self._open.extend({name: np.asarray(arrays[name])[start:stop]
                               for name in self._open.arrays()})
            start = stop
            self._seal_if_full()

    def _seal_if_full(self) -> None:
        if self.path is not None and self._open.count == self.chunk_frames:
            self._write_open()
            self._sealed += 1
            self._open.clear()
            self._written = 0

    def arrays(self) -> dict[str, np.ndarray]:
        """The frames held in memory (every frame without a path; else the open chunk's):
        ``time`` (T,), ``position`` (T, N, 3), ``quaternion`` (T, N, 4), ``iterations``,
        ``retries``, ``unconverged``, ``step`` (T,), and each extra variable (T, …)."""
        return {k: v.copy() for k, v in self._open.arrays().items()}

    def due(self) -> bool:
        """Whether enough wall time has passed for another commit."""
        if self._committed == 0:
            return True
        wait = max(self.commit_interval, 10.0 * self._last_cost)
        return _time.monotonic() - self._last_commit >= wait

    def _write_open(self) -> None:
        first = self._sealed * self.chunk_frames
        path = self.path / chunk_name(self._sealed)
        _write_chunk(path, self._open.arrays(), self.segments, first, self.attributes,
                     self.extras)
        self._written = self._open.count

    def commit(self, checkpoint: Checkpoint | None, status: str) -> None:
        """Write the open chunk's new frames, then the checkpoint and ``status``, atomically.

        Parameters
        ----------
        checkpoint : Checkpoint or None
            The solver state to resume from (None: a trajectory that cannot be continued).
        status : str
            The run's ``status`` attribute.
        """
        if self.path is None:
            raise ValueError("a writer without a path keeps its frames in memory: there is "
                             "nothing to commit")
        start = _time.monotonic()
        if self._open.count > self._written:
            self._write_open()
        attrs = {**self.attributes, "status": status, "frames": self.frames,
                 "frames_per_chunk": self.chunk_frames}
        _write_checkpoint_file(self.path, attrs, None if checkpoint is None else
                               lambda f: write_checkpoint_group(f, checkpoint))
        self._committed = self.frames
        self._last_commit = _time.monotonic()
        self._last_cost = self._last_commit - start


def _write_checkpoint_file(folder: Path, attrs: dict,
                           write_group: Callable | None) -> None:
    """Write a folder's ``checkpoint.nc`` atomically: the root attributes ``attrs`` and,
    with ``write_group``, the group it writes in the open h5netcdf file."""
    import h5netcdf

    with replaced_atomically(folder / CHECKPOINT_FILE) as tmp, h5netcdf.File(tmp, "w") as f:
        set_attributes(f, attrs)
        if write_group is not None:
            write_group(f)


def _copy_group(src, dst) -> None:
    """Copy an h5netcdf group (its own dimensions, variables, attributes and subgroups,
    recursively) into the new group ``dst``, exactly (same dtypes, same values)."""
    dst.dimensions = {name: dim.size for name, dim in src.dimensions.items()}
    for name, var in src.variables.items():
        copy = dst.create_variable(name, var.dimensions, data=var[...])
        for key, value in var.attrs.items():
            copy.attrs[key] = value
    for key, value in src.attrs.items():
        dst.attrs[key] = value
    for name, group in src.groups.items():
        _copy_group(group, dst.create_group(name))


def is_final(status: str | None) -> bool:
    """Whether a run with this ``status`` has ended.

    Parameters
    ----------
    status : str or None
        A run's ``status`` attribute (None: unknown).

    Returns
    -------
    bool
        True for ``completed``, ``stopped: …`` and ``failed: …``
        (:data:`~flagellum.store.layout.FINAL_STATUSES`); False for ``running``,
        ``interrupted by …`` and None.
    """
    return status is not None and str(status).startswith(FINAL_STATUSES)


def consolidate(folder: str | os.PathLike[str], path: str | os.PathLike[str]) -> Path:
    """Write the committed frames, attributes and checkpoint of a run folder as one
    NetCDF-4 file (format 3), atomically.

    Parameters
    ----------
    folder : path-like
        A run folder (format 2).
    path : path-like
        The file to write (``RUN.nc``; a file there is replaced, only once the new one is
        complete: a kill at any instant leaves the previous file or the new one).

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    RunFileError
        If ``folder`` is not a readable run folder, or ``path`` is a folder.

    Notes
    -----
    The frames are streamed one chunk (K frames, about 4 MiB) at a time: the memory used
    does not depend on the length of the run, and the time is that of writing the
    frames once (``docs/trajectory-format.md`` gives it for a 100-beat run). The file
    is not compressed (as the chunks), so every value is copied bit for bit; the
    ``checkpoint`` group is copied exactly, so the file resumes as the folder would.
    """
    import h5netcdf

    folder, path = Path(folder), Path(path)
    if path.is_dir():
        raise RunFileError(f"cannot write the run file {path}: a folder is in the way "
                           "(a run folder of an earlier version: move it or remove it).")
    attrs = folder_attributes(folder)
    frames, k = int(attrs["frames"]), int(attrs["frames_per_chunk"])
    root = {key: value for key, value in attrs.items()
            if key not in ("frames", "frames_per_chunk", "first_frame")}
    root["format_version"] = FORMAT_VERSION
    try:
        with replaced_atomically(path) as tmp, h5netcdf.File(tmp, "w") as out, \
                h5netcdf.File(folder / chunk_name(0), "r") as first:
            out.dimensions = {**{name: dim.size for name, dim in first.dimensions.items()},
                              "time": frames}
            timed = []
            for name, var in first.variables.items():
                if var.dimensions[:1] == ("time",):
                    copy = out.create_variable(name, var.dimensions, var.dtype)
                    timed.append(name)
                else:
                    copy = out.create_variable(name, var.dimensions, data=var[...])
                for key, value in var.attrs.items():
                    copy.attrs[key] = value
            for index in range(math.ceil(frames / k)):
                start = index * k
                rows = min(k, frames - start)
                chunk = read_chunk(folder / chunk_name(index), rows, timed)
                for name in timed:
                    out.variables[name][start:start + rows] = chunk[name]
            set_attributes(out, root)
            with h5netcdf.File(folder / CHECKPOINT_FILE, "r") as cp:
                if "checkpoint" in cp.groups:
                    _copy_group(cp.groups["checkpoint"], out.create_group("checkpoint"))
    except KeyError as exc:  # (an OSError is the disk's: the caller reports it)
        raise RunFileError(f"cannot consolidate {folder} into {path}: {exc}") from None
    return path


#: Root attribute of a run file reduced by :func:`keep_window`: the time of its first
#: kept frame (the file's frames before it were dropped)
KEPT_FROM_ATTR = "kept_from_time"


def keep_window(path: str | os.PathLike[str], first_time: float, note: str) -> Path:
    """Reduce a finished run file to its frames from ``first_time`` on, in single precision.

    What a sweep keeps of a run by default (``keep = "analysed"``): the frames its
    analysis read, with the positions, orientations and every other floating-point frame
    variable as float32 (``time`` stays float64, so that the phases of the frames are
    exact), compressed (zlib, shuffled), and no checkpoint (the file cannot be resumed; it
    is a record of the beat, not a restart). The root attributes are kept, with
    ``kept_from_time``, ``kept_frames`` (frames of the original run) and ``kept`` (``note``)
    added, and ``exact_positions`` kept: a float32 position (7 digits) is exact to the
    analysis, whose noise threshold is 1e-3 of the spacing. Written under a temporary name
    and renamed onto ``path``: a kill at any instant leaves the whole run or the reduced
    one.

    Parameters
    ----------
    path : path-like
        A finished run file (format 3, ``RUN.nc``).
    first_time : float
        Time of the first frame to keep.
    note : str
        What was kept, in words (the ``kept`` attribute).

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    RunFileError
        If ``path`` is not a finished run file, or no frame is at or after ``first_time``.
    """
    import h5netcdf

    path = Path(path)
    if not path.is_file():
        raise RunFileError(f"cannot reduce {path}: it is not a finished run file.")
    with h5netcdf.File(path, "r") as src:
        time = np.asarray(src.variables["time"][:])
        start = int(np.searchsorted(time, first_time - 1e-9 * max(abs(first_time), 1e-300)))
        if start >= time.size:
            raise RunFileError(f"cannot reduce {path}: no frame at or after t = {first_time}.")
        with replaced_atomically(path) as tmp, h5netcdf.File(tmp, "w") as out:
            out.dimensions = {**{name: dim.size for name, dim in src.dimensions.items()},
                              "time": time.size - start}
            for name, var in src.variables.items():
                timed = var.dimensions[:1] == ("time",)
                data = var[start:] if timed else var[...]
                if timed and name != "time" and np.asarray(data).dtype.kind == "f":
                    data = np.asarray(data, dtype=np.float32)
                    chunks = (min(200, data.shape[0]), *data.shape[1:])
                    copy = out.create_variable(name, var.dimensions, data=data, chunks=chunks,
                                               compression="gzip", compression_opts=4,
                                               shuffle=True)
                else:
                    copy = out.create_variable(name, var.dimensions, data=data)
                for key, value in var.attrs.items():
                    copy.attrs[key] = value
            attrs = {key: plain_value(value) for key, value in src.attrs.items()}
            attrs.update({KEPT_FROM_ATTR: float(time[start]), "kept_frames": int(time.size),
                          "kept": str(note)})
            set_attributes(out, attrs)
    return path


def finish_run(path: str | os.PathLike[str]) -> bool:
    """Turn the run named ``path`` into its one file if it has ended.

    When the in-progress folder ``RUN.nc.partial`` holds a run that has ended (its status
    is final: :func:`is_final`), it is consolidated into ``RUN.nc`` (:func:`consolidate`)
    and removed. Called by the simulation when a run ends, and again by ``--resume`` and
    the sweeps for a run killed while it was being consolidated.

    Parameters
    ----------
    path : path-like
        ``RUN.nc``.

    Returns
    -------
    bool
        Whether a folder was consolidated (False: no folder, or a run still in progress).
    """
    path = Path(path)
    folder = partial_folder(path)
    if not is_run_folder(folder):
        return False
    if not is_final(folder_attributes(folder).get("status")):
        return False
    consolidate(folder, path)
    _remove_run_folder(folder)
    for leftover in _leftovers(path):  # of a process killed while consolidating it before
        remove_temporary(leftover)
    sync_folder(path.parent)
    return True


def prepare_resume(path: str | os.PathLike[str]) -> Path:
    """The in-progress folder to continue the run named ``path`` in, made if needed.

    Parameters
    ----------
    path : path-like
        ``RUN.nc``.

    Returns
    -------
    Path
        ``RUN.nc.partial``: as it is when it is a run folder; else moved there from a run
        folder of the previous version named ``RUN.nc``; else built (under a temporary
        name, then renamed) from the run's file (format 3 or 1), which is left as it is
        until the resumed run ends and :func:`finish_run` replaces it.

    Raises
    ------
    RunFileError
        If there is no run at ``path``.
    """
    path = Path(path)
    folder = partial_folder(path)
    if is_run_folder(folder):
        return folder
    if folder.exists():  # a folder that no commit completed: nothing to keep
        _remove_run_folder(folder)
    if path.is_dir():
        if not is_run_folder(path):
            raise RunFileError(f"cannot resume {path}: it is a folder but not a run folder "
                               "(no checkpoint.nc).")
        os.replace(path, folder)  # the previous version's layout: continued, then one file
        sync_folder(path.parent)
        return folder
    if not path.is_file():
        raise RunFileError(f"cannot resume {path}: no such run.")
    with replaced_atomically(folder) as tmp:
        _folder_from_file(path, tmp)
    return folder


def _folder_from_file(path: Path, folder: Path) -> None:
    """Write the run file ``path`` (format 3 or 1) as a run folder at ``folder``: its
    frames (one slice at a time), attributes and checkpoint group, exactly."""
    import h5netcdf

    attrs = run_attributes(path)
    base = {k: v for k, v in attrs.items() if k not in WRITER_ATTRS}
    with h5netcdf.File(path, "r") as f:
        extras = _declared_extras(f, attrs)
        segments = int(f.variables["position"].shape[1])
        writer = RunWriter(folder, segments, base, extras=extras)
        for arrays in iter_run_chunks(path):
            writer.add_frames(arrays)
        if writer._open.count:  # the open chunk (full ones are written as they fill)
            writer._write_open()
        done = {**writer.attributes, "status": str(attrs.get("status", "running")),
                "frames": writer.frames, "frames_per_chunk": writer.chunk_frames}
        group = f.groups.get("checkpoint")
        _write_checkpoint_file(folder, done, None if group is None else
                               lambda out: _copy_group(group, out.create_group("checkpoint")))


def _declared_extras(f, attrs: dict) -> ExtraVariables | None:
    """The extra variables of an open run file, as the :class:`ExtraVariables` that wrote
    them (dimensions, dtypes, ``long_name`` and ``units``)."""
    declared = declared_extras(attrs)
    if not declared:
        return None
    own = ("time", "segment", *COMPONENTS)
    variables, sizes = {}, {}
    for name, dims in declared.items():
        var = f.variables[name]
        variables[name] = (tuple(dims[1:]), var.dtype,
                           {k: str(v) for k, v in var.attrs.items() if k in ("long_name",
                                                                            "units")})
        sizes.update({d: f.dimensions[d].size for d in dims if d not in own})
    return ExtraVariables(variables, sizes)


def _leftovers(path: Path) -> list[Path]:
    """Temporary files and folders of the run named ``path`` left beside it by a process
    killed while writing them (its file, its in-progress folder being built)."""
    pattern = re.compile(rf"\.{re.escape(path.name)}(?:{re.escape(PARTIAL_SUFFIX)})?"
                         rf"\.\d+{re.escape(TEMPORARY_SUFFIX)}")
    return [p for p in path.parent.glob(f".{path.name}*{TEMPORARY_SUFFIX}")
            if pattern.fullmatch(p.name)]


def _refuse_strangers(folder: Path) -> None:
    """Raise RunFileError if ``folder`` holds anything but a run's files (``checkpoint.nc``,
    ``frames-*.nc`` and temporary files)."""
    strangers = [p.name for p in folder.iterdir() if not (
        p.name == CHECKPOINT_FILE or p.match(CHUNK_GLOB) or p.name.endswith(TEMPORARY_SUFFIX))]
    if strangers:
        raise RunFileError(f"{folder} is a folder that is not a run (it holds "
                           f"{', '.join(sorted(strangers)[:3])}); it was left alone.")


def _remove_run_folder(folder: Path) -> None:
    """Delete a run folder; refuse (RunFileError) one holding anything but a run's files."""
    _refuse_strangers(folder)
    shutil.rmtree(folder)


def remove_run(path: str | os.PathLike[str]) -> None:
    """Delete the run named ``path``: its file (or the run folder of an earlier version
    there), its in-progress folder ``RUN.nc.partial`` and the temporary files a killed
    writer left beside them; nothing when there is none.

    Raises
    ------
    RunFileError
        If ``path`` or ``RUN.nc.partial`` is a folder holding anything but a run's files
        (``checkpoint.nc``, ``frames-*.nc`` and temporary files): nothing is deleted.
    """
    path = Path(path)
    folders = [p for p in (path, partial_folder(path)) if p.is_dir() and not p.is_symlink()]
    for folder in folders:  # check both before deleting either
        _refuse_strangers(folder)
    for folder in folders:
        shutil.rmtree(folder)
    if path not in folders:
        with contextlib.suppress(FileNotFoundError):
            path.unlink()
    for leftover in _leftovers(path):
        remove_temporary(leftover)
