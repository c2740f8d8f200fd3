"""Stability of the planar beat at k = 2π (docs/reports/thesis-labels.md, benchmarks/k2pi_map.py).

At S = 5, A = 5 (the thesis's rolling-planar example, fig. 4.7(b)) the planar beat of
the model is strongly stable: an out-of-plane perturbation falls by two orders of
magnitude within two beats. At
S = 5, A = 18 the same perturbation grows into a three-dimensional beat within a few
beats. Both hold with the correct and with the authors' couplings. The pair pins down
the out-of-plane dynamics: a wrong twist coupling, a lost out-of-plane force or torque,
or an over-damped solver would break one of them.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from flagellum import SimulationConfig, simulate
from flagellum.analysis.geometry import principal_extents


def out_of_plane_extent(position: np.ndarray) -> np.ndarray:
    """σ3 / L of the centred centreline of each frame (position (T, N, 3), L = 1)."""
    return principal_extents(position)[:, 2]


def run(a: float, tensors: str, beats: int) -> np.ndarray:
    cfg = SimulationConfig(
        fluid={"tensors": tensors},
        driving={"S": [0.0, 0.0, 5.0], "A": [0.0, 0.0, a], "k": [0.0, 0.0, 2 * math.pi]},
        time={"beat_cycles": beats},
        initial={"perturbation": 1e-3},
        output={"per_beat": 20},
    )
    return out_of_plane_extent(simulate(cfg).position.values)


@pytest.mark.parametrize("tensors", ["swan-brady", "authors"])
def test_planar_beat_at_S5_A5_is_stable(tensors):
    extent = run(5.0, tensors, 4)
    seeded = extent[1:20].max()  # frame 0 is straight: its "plane" is undefined
    assert seeded > 1e-7  # the seed is visible in the first beat
    # down by more than two orders of magnitude after two beats, and it stays down
    assert extent[40:].max() < 1e-2 * seeded


@pytest.mark.parametrize("tensors", ["swan-brady", "authors"])
def test_same_perturbation_grows_at_S5_A18(tensors):
    extent = run(18.0, tensors, 4)
    assert extent[-20:].min() > 10 * extent[1:20].max()
    assert extent[-20:].min() > 1e-2  # a three-dimensional beat
