"""Shared fixtures: the oracle's reference data, kept in the repository.

The small trajectories of the authors' solver (``free_*``, ``wall_*``) and the
independent mobility matrices (``mobility_*``) are copied from the team's
``shared/reference`` into ``tests/data/`` (see its README), so every clone runs
the oracle. A missing file is a failure, never a skip: a suite that skips its
oracle reports green on wrong physics.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from flagellum import SimulationConfig

DATA = Path(__file__).resolve().parent / "data"

#: The reference files the default suite needs (all under ``tests/data``).
REFERENCE_FILES = (
    "free_rft_S9_A15_k4pi.npz",
    "free_rft_S9_A15_k4pi_tight.npz",
    "free_rpy_S9_A15_k4pi.npz",
    "free_rpy_S9_A15_k4pi_tight.npz",
    "wall_rpy_S9_A12_k4pi_h03.npz",
    "wall_rpy_S9_A12_k4pi_h03_tight.npz",
    "twoaxis_S7_A0-12-12_k0-4pi-2pi.npz",
    "long_free_rpy_S5_A5_k2pi_dt1.6e-7_first12.npz",
    "long_free_rpy_S5_A5_k2pi_dt1.6e-8_first12.npz",
    "long_free_rpy_S9_A10_k4pi_dt1.6e-7_first12.npz",
    "mobility_free_bent12.npz",
    "mobility_free_chain10.npz",
    "mobility_free_helix20.npz",
    "mobility_wall_chain10_h2a.npz",
    "mobility_wall_chain10_h40a.npz",
    "mobility_wall_chain10_h5a.npz",
    "mobility_wall_helix20.npz",
)


def reference_file(name: str) -> Path:
    """Path of a reference file in ``tests/data``; fails the test when it is missing."""
    path = DATA / name
    if not path.is_file():
        pytest.fail(f"oracle data missing: {path} (the repository ships it; restore it "
                    f"from shared/reference/{name})", pytrace=False)
    return path


@pytest.fixture(scope="session")
def reference_dir() -> Path:
    """``tests/data``, checked to hold every file of :data:`REFERENCE_FILES` (else fail)."""
    for name in REFERENCE_FILES:
        reference_file(name)
    return DATA


#: ``shared/reference`` beside the repository, or where ``$FLAGELLUM_SHARED_REFERENCE``
#: says (a clone elsewhere): the full ``long_*`` runs (slow suite only).
SHARED_REFERENCE = Path(os.environ.get("FLAGELLUM_SHARED_REFERENCE") or
                        Path(__file__).resolve().parents[2] / "shared" / "reference")


@pytest.fixture(scope="session")
def shared_reference_dir() -> Path:
    """The team's ``shared/reference`` (the long runs, 21 MB, not copied into the
    repository); fails, never skips, when it is absent: only slow tests use it."""
    if not SHARED_REFERENCE.is_dir():
        pytest.fail(f"the slow oracle tests need {SHARED_REFERENCE} (the team's shared "
                    "reference data beside the repository; elsewhere set "
                    "FLAGELLUM_SHARED_REFERENCE to its folder)", pytrace=False)
    return SHARED_REFERENCE


def oracle_config(ref, *, steps: int | None = None, solver: dict | None = None) -> SimulationConfig:
    """The configuration of an oracle trajectory ``ref`` (an opened ``npz``): its filament,
    fluid (authors' couplings), driving and step, started straight with no perturbation.

    ``steps`` shortens the run (default: the file's own step count); ``solver`` is the
    ``[solver]`` section (default: our solver at the reference's own settings).
    """
    wall = float(ref["wall_height"])
    return SimulationConfig(
        filament={
            "segments": int(ref["segments"]),
            "radius": float(ref["radius"]),
            "spacing": float(ref["spacing"]),
            "bending_stiffness": float(ref["bending_stiffness"]),
            "twist_stiffness": float(ref["twist_stiffness"]),
        },
        fluid={
            "viscosity": float(ref["viscosity"]),
            "model": str(ref["model"]),
            "tensors": "authors",
            **({"wall_height": wall} if wall > 0 else {}),
        },
        driving={"S": ref["S"].tolist(), "A": ref["A"].tolist(), "k": ref["k"].tolist()},
        # the published scheme: BDF2, the moments at the start of each step
        time={"dt": float(ref["dt"]), "steps": int(steps or ref["steps"]), "order": 2,
              "driving_time": "start"},
        initial={"perturbation": 0.0},
        solver=solver or {},
    )
