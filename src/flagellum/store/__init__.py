"""The trajectory store: the one place that writes and reads run files and track files.

- :mod:`flagellum.store.writer`: simulations, appended while they run to a run folder
  ``RUN.nc.partial`` (chunk files of frames and an atomically replaced checkpoint;
  format 2), consolidated when they end into one NetCDF-4 file ``RUN.nc`` (format 3,
  :func:`finish_run`); finished files, format-1 files and run folders of the previous
  version continued by ``--resume`` (:func:`prepare_resume`).
  :mod:`flagellum.store.reader` reads every format,
  :mod:`flagellum.store.layout` names the files and variables, and
  :mod:`flagellum.store.checkpoint` holds what ``--resume`` needs.
- :mod:`flagellum.store.files`: single-file trajectories: tracks, the analysis' files,
  other people's NetCDF/HDF5 data.
- :class:`~flagellum.store.ExtraVariables`: more per-frame variables that a model
  declares (the Cosserat rod's sliding, motor force and shear), written in every chunk
  and read back with the frames.
- :mod:`flagellum.store.atomic`: the write-then-rename discipline every file goes through.

The layouts are described in ``docs/trajectory-format.md``.
"""

from __future__ import annotations

from flagellum.store.checkpoint import Checkpoint
from flagellum.store.errors import RunFileError, TrajectoryError
from flagellum.store.files import (
    dataset_centrelines,
    load_dataset,
    read_centrelines,
    write_centrelines,
    write_dataset,
)
from flagellum.store.layout import (
    FOLDER_FORMAT_VERSION,
    FORMAT_VERSION,
    PARTIAL_SUFFIX,
    ExtraVariables,
    partial_folder,
    with_exactness,
)
from flagellum.store.reader import (
    RunFrame,
    frames_dataset,
    is_resumable,
    is_run_folder,
    iter_run_chunks,
    open_run,
    read_checkpoint,
    read_frame,
    read_run,
    run_attributes,
    run_exists,
    run_source,
    run_status,
)
from flagellum.store.writer import (
    KEPT_FROM_ATTR,
    RunWriter,
    consolidate,
    finish_run,
    is_final,
    keep_window,
    prepare_resume,
    remove_run,
)

__all__ = [
    "FOLDER_FORMAT_VERSION",
    "KEPT_FROM_ATTR",
    "FORMAT_VERSION",
    "PARTIAL_SUFFIX",
    "Checkpoint",
    "ExtraVariables",
    "RunFileError",
    "RunFrame",
    "RunWriter",
    "TrajectoryError",
    "frames_dataset",
    "is_resumable",
    "is_run_folder",
    "keep_window",
    "iter_run_chunks",
    "load_dataset",
    "open_run",
    "partial_folder",
    "prepare_resume",
    "consolidate",
    "dataset_centrelines",
    "finish_run",
    "is_final",
    "read_centrelines",
    "read_checkpoint",
    "read_frame",
    "read_run",
    "remove_run",
    "run_attributes",
    "run_exists",
    "run_source",
    "run_status",
    "with_exactness",
    "write_centrelines",
    "write_dataset",
]
