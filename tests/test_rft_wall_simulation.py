"""Resistive-force theory above a wall, in the simulator, against its slender limit.

A thin straight RFT filament parallel to the wall (all segments at height h) bending
slightly under a constant moment moves only sideways, resisted by C_n alone (rotation
drag 8πμa³ is ~1e-3 of the bending resistance at a = ΔL/25; the bend is linear at
A = 0.05). Its relaxation is then the free-space one with time rescaled by the ratio of
normal mobilities 1/C_n (Katz et al. 1975, the branch set by h/L) to the free-space
(ln(0.09 L/a) + 1/2)/(4πμΔL): frame for frame, when the steps are rescaled too.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from flagellum import SimulationConfig, simulate

A, DL, N, DT = 0.002, 0.05, 20, 1e-3
L = N * DL


def normal_mobility_ratio(h: float) -> float:
    """(1/C_n above the wall) / (1/C_n in free space), the documented branches."""
    free = math.log(0.09 * L / A) + 0.5
    if h / L > 10:
        wall = math.log(2 * L / A) + 0.5
    elif h / L > 1:
        wall = math.log(2 / A) + 0.193 - 3 * L / (4 * h)
    else:
        wall = math.log(2 * h / A)
    return wall / free


def relax(wall_height: float | None, dt: float):
    fluid = {"model": "rft"} | ({} if wall_height is None else {"wall_height": wall_height})
    return simulate(SimulationConfig(
        filament={"segments": N, "radius": A, "spacing": DL}, fluid=fluid,
        driving={"S": [0, 0, 0.0], "A": [0, 0, 0.05], "k": [0, 0, 0.0]},
        time={"dt": dt, "steps": 40}, output={"every": 10}, initial={"perturbation": 0.0}))


@pytest.fixture(scope="module")
def free():
    return relax(None, DT)


@pytest.mark.parametrize("height", [0.5, 4.0, 15.0])  # near, middle, far branch
def test_wall_rft_is_free_rft_with_rescaled_time(free, height):
    ratio = normal_mobility_ratio(height)
    wall = relax(height, DT / ratio)
    assert wall.attrs["status"] == "completed"
    y_free, y_wall = free.position.values[..., 1], wall.position.values[..., 1]
    scale = np.abs(y_free).max()
    assert scale > 1e-3  # it did bend
    assert np.abs(y_wall - y_free).max() < 1e-4 * scale
    # it stays at its height: RFT forces parallel to the wall move it parallel to it
    np.testing.assert_allclose(wall.position.values[..., 2], height, atol=1e-12)
    # and the rescaling matters: the wall speeds the relaxation up by 44-72 %
    same_steps = relax(height, DT)
    assert np.abs(same_steps.position.values[..., 1] - y_free).max() > 0.03 * scale
