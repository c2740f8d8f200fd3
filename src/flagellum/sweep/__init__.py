"""Sweeps: phase maps and parameter walks as one command (``flagellum sweep``).

A sweep file names a base configuration and axes (dotted keys of the simulate
configuration); :func:`load_sweep` expands them into runs keyed by a hash of their
resolved settings, :func:`run_sweep` executes the missing ones (in this process, on
every local core, or through Dask ``distributed``), analyses each and keeps the
catalogue (``CATALOGUE/runs.csv``); :mod:`flagellum.viz.phasemap` draws it. See
``docs/sweeps.md``.
"""

from flagellum.sweep.catalogue import read_table
from flagellum.sweep.keys import run_key
from flagellum.sweep.runner import CatalogueError, SweepResult, run_sweep
from flagellum.sweep.spec import Highlight, Point, Sweep, load_sweep

__all__ = [
    "CatalogueError",
    "Highlight",
    "Point",
    "Sweep",
    "SweepResult",
    "load_sweep",
    "read_table",
    "run_key",
    "run_sweep",
]
