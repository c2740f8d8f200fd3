"""Writing run folders: a simulation's frames appended in chunk files, with an atomic
checkpoint.

Layout (format 2, ``docs/trajectory-format.md``): the run ``RUN.nc`` is a folder ::

    RUN.nc/checkpoint.nc        root attributes, status, committed frame count and the
                                solver checkpoint (group ``checkpoint``); replaced at
                                every commit
    RUN.nc/frames-000000.nc     frames 0 … K-1        (complete, never changed again)
    RUN.nc/frames-000001.nc     frames K … 2K-1
    …
    RUN.nc/frames-00000j.nc     the open chunk: the frames since the last full chunk,
                                replaced (with more frames) at every commit

Every file is a complete NetCDF-4 file written under a temporary name and renamed onto
its own (:mod:`flagellum.store.atomic`), so no file of the folder is ever seen half
written, whatever instant a SIGKILL lands at. A commit writes the open chunk (at most
``K`` frames) and then the checkpoint: its cost, and the memory the writer holds, depend
on ``K`` (about 4 MiB of frames), not on the length of the run. The checkpoint's
``frames`` attribute is what was committed: a chunk may hold frames beyond it (written
just before a kill), which the reader ignores and a resumed run recomputes.

A model can declare more per-frame variables (:class:`~flagellum.store.ExtraVariables`,
the writer's ``extras``): they are written in every chunk beside the frame variables
and named in the ``extra_variables`` attribute.

Format 1 (single files, every frame and the checkpoint rewritten at each commit) is
read by :mod:`flagellum.store.reader`; :meth:`RunWriter.reopen` converts it to a folder.
"""

from __future__ import annotations

import contextlib
import math
import os
import shutil
import time as _time
from pathlib import Path

import numpy as np

from flagellum.state import RodState
from flagellum.store.atomic import TEMPORARY_SUFFIX, replaced_atomically, sync_folder
from flagellum.store.checkpoint import Checkpoint, read_checkpoint_group, write_checkpoint_group
from flagellum.store.errors import RunFileError
from flagellum.store.layout import (
    CHECKPOINT_FILE,
    CHUNK_GLOB,
    COMPONENTS,
    EXTRA_ATTR,
    FORMAT_VERSION,
    FRAME_VARIABLES,
    SEGMENT_ATTRS,
    WRITER_ATTRS,
    ExtraVariables,
    chunk_name,
    frames_per_chunk,
    set_attributes,
)
from flagellum.store.reader import folder_attributes, read_chunk, read_run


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
        The run folder (``RUN.nc``); it must not exist (see :func:`remove_run`). None keeps
        every frame in memory instead (:meth:`arrays`, :func:`frames_dataset`).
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
        self.attributes = {**attributes, "format_version": FORMAT_VERSION, "exact_positions": 1}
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
            A run folder, or a format-1 run file (converted to a folder first; the old
            file is kept beside it as ``RUN.nc.format1``).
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
        if path.is_file():
            _convert_format1(path)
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
        import h5netcdf

        if self.path is None:
            raise ValueError("a writer without a path keeps its frames in memory: there is "
                             "nothing to commit")
        start = _time.monotonic()
        if self._open.count > self._written:
            self._write_open()
        attrs = {**self.attributes, "status": status, "frames": self.frames,
                 "frames_per_chunk": self.chunk_frames}
        with replaced_atomically(self.path / CHECKPOINT_FILE) as tmp, \
                h5netcdf.File(tmp, "w") as f:
            set_attributes(f, attrs)
            if checkpoint is not None:
                write_checkpoint_group(f, checkpoint)
        self._committed = self.frames
        self._last_commit = _time.monotonic()
        self._last_cost = self._last_commit - start


def remove_run(path: str | os.PathLike[str]) -> None:
    """Delete a run (folder or file); nothing when it does not exist.

    Raises
    ------
    RunFileError
        If ``path`` is a folder holding anything but a run's files (``checkpoint.nc``,
        ``frames-*.nc`` and temporary files): it is not deleted.
    """
    path = Path(path)
    if path.is_dir() and not path.is_symlink():
        strangers = [p.name for p in path.iterdir() if not (
            p.name == CHECKPOINT_FILE or p.match(CHUNK_GLOB) or p.name.endswith(TEMPORARY_SUFFIX))]
        if strangers:
            raise RunFileError(f"{path} is a folder that is not a run (it holds "
                               f"{', '.join(sorted(strangers)[:3])}); it was left alone.")
        shutil.rmtree(path)
    else:
        with contextlib.suppress(FileNotFoundError):
            path.unlink()


def _convert_format1(path: Path) -> None:
    """Turn a format-1 run file into a run folder at the same path (old file kept).

    The folder is built beside it, the file renamed to ``RUN.nc.format1`` and the folder
    renamed onto ``RUN.nc``: a kill in between leaves both, and the file.
    """
    import h5netcdf

    backup = path.with_name(path.name + ".format1")
    if backup.exists():
        raise RunFileError(f"cannot convert {path} to a run folder: {backup} is in the way.")
    arrays, attrs = read_run(path)
    with h5netcdf.File(path, "r") as f:
        checkpoint = read_checkpoint_group(f.groups["checkpoint"]) \
            if "checkpoint" in f.groups else None
    base = {k: v for k, v in attrs.items() if k not in WRITER_ATTRS}
    building = path.with_name(f".{path.name}.{os.getpid()}.converting")
    remove_run(building)
    writer = RunWriter(building, arrays["position"].shape[1], base)
    writer.add_frames(arrays)
    writer.commit(checkpoint, str(attrs.get("status", "running")))
    os.replace(path, backup)
    os.replace(building, path)
    sync_folder(path.parent)
