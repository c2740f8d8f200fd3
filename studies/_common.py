"""What the studies share: where they write, how they read a run file, one d3-driven setup.

Studies are scripts that answer a question about the physics and record the answer
(JSON, PNG) in ``docs/reports/<topic>/``, beside the report that discusses it; speed and
accuracy measurements live in ``benchmarks/``. Run them from the repository root as modules, e.g.
``python -m studies.thesis_labels --help``, so that ``studies`` is a package and they
import each other (and this module) without touching ``sys.path``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

#: The repository root (this file is ``studies/_common.py``).
ROOT = Path(__file__).resolve().parents[1]

#: The research reports and, one folder per topic beside each, the results the studies
#: write (each folder's README names the script that writes its files).
REPORTS = ROOT / "docs" / "reports"

#: Where the thesis-label studies record their results (JSON, PNG).
THESIS_LABELS = REPORTS / "thesis_labels"

#: Where the linear stability studies (``studies/stability/``) record their results.
STABILITY = REPORTS / "stability"

#: Frames saved per beat by the stability and continuation studies (``[output] per_beat``).
PER_BEAT = 20


def runs_dir(name: str) -> Path:
    """Folder ``out/<name>/`` of the repository (gitignored) for a study's run files, created."""
    path = ROOT / "out" / name
    path.mkdir(parents=True, exist_ok=True)
    return path


def read_run(path: str | Path) -> tuple[np.ndarray, dict[str, Any]]:
    """Centrelines and attributes of a run file, through the package's one reader.

    Parameters
    ----------
    path : str or Path
        A run file of ``flagellum simulate`` (``docs/trajectory-format.md``).

    Returns
    -------
    position : numpy.ndarray, shape (T, N, 3)
        Segment centres of the T saved frames with finite values (length units).
    attrs : dict
        The file's attributes as plain Python values (``status``, ``length``,
        ``config_toml``, ...).
    """
    from flagellum.analysis.trajectory import read_trajectory

    traj = read_trajectory(path)
    return traj.position, traj.attrs


def extent_per_beat(position: np.ndarray, length: float, per_beat: int = PER_BEAT) -> np.ndarray:
    """Median out-of-plane extent σ3/L per beat of centrelines saved ``per_beat`` a beat.

    Parameters
    ----------
    position : numpy.ndarray, shape (T, N, 3)
        Centrelines (length units).
    length : float
        Filament length L (length units).
    per_beat : int
        Frames per beat of ``position``.

    Returns
    -------
    numpy.ndarray, shape (T // per_beat,)
        Dimensionless σ3/L of each complete beat (:mod:`flagellum.analysis.growth`).
    """
    from flagellum.analysis.growth import extent_per_beat as per_beat_extent

    return per_beat_extent(position, length, per_beat)


def d3_driving(S: float, A: float, k: float) -> dict[str, list[float]]:
    """``[driving]`` table of a wave along d3 only (the thesis's driving), dimensionless."""
    return {"S": [0.0, 0.0, float(S)], "A": [0.0, 0.0, float(A)], "k": [0.0, 0.0, float(k)]}


def load_results(path: Path) -> dict[str, Any]:
    """The JSON mapping of a study's earlier results, or ``{}`` when there is none yet."""
    return json.loads(path.read_text()) if path.exists() else {}


def k_label(k: float) -> str:
    """Wavenumber as it appears in result keys and file names, e.g. ``k2pi``."""
    return f"k{k / math.pi:g}pi"


def catalogue_arguments(doc: str, what: str, argv: list[str] | None = None):
    """The command line of a study of a filled sweep catalogue: ``CATALOGUE [--json OUT]
    [--figure OUT.png]`` (``what`` names the catalogue in the help), parsed."""
    import argparse

    parser = argparse.ArgumentParser(description=doc.splitlines()[0])
    parser.add_argument("catalogue", type=Path, help=f"filled {what} sweep catalogue")
    parser.add_argument("--json", type=Path, default=None, help="write the table here")
    parser.add_argument("--figure", type=Path, default=None, help="write the figure here")
    return parser.parse_args(argv)
