"""Beat analysis of flagellar trajectories (simulated or from a microscope).

Plain functions on arrays; the analysis reads trajectory files and never imports
the simulator. Entry points:

* :func:`beat_report` -- the whole analysis as a :class:`BeatReport`: typed stage
  results, ``to_dict()`` (the JSON of ``flagellum analyze``) and ``to_dataset()``
  (the per-frame fields as an :class:`xarray.Dataset`);
* :func:`read_trajectory` / :func:`from_array` -- input from any NetCDF/HDF5 file
  with ``time`` and ``position`` in its root group, or from an array;
* the stages of :func:`beat_report`, in order: :mod:`~flagellum.analysis.window`,
  :mod:`~flagellum.analysis.shape`, :mod:`~flagellum.analysis.modes`,
  :mod:`~flagellum.analysis.kinematics`, :mod:`~flagellum.analysis.classify`;
* the tools they use: :mod:`~flagellum.analysis.geometry`, :mod:`~flagellum.analysis.pod`,
  :mod:`~flagellum.analysis.spectra`, :mod:`~flagellum.analysis.swimming`;
* :mod:`~flagellum.analysis.synthetic`: analytic waveforms with known answers.

See ``docs/analysis.md``.
"""

from flagellum.analysis.classify import LABELS, Classification, Criteria, classify
from flagellum.analysis.report import BeatReport, beat_report
from flagellum.analysis.trajectory import (
    Trajectory,
    TrajectoryError,
    from_array,
    read_trajectory,
    write_trajectory,
)

__all__ = [
    "LABELS",
    "BeatReport",
    "Classification",
    "Criteria",
    "Trajectory",
    "TrajectoryError",
    "beat_report",
    "classify",
    "from_array",
    "read_trajectory",
    "write_trajectory",
]
