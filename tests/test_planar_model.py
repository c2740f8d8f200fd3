"""The planar model (flagellum.planar) is the 3D rod restricted to its plane.

* From a state of the planar beat, the full 3D solver (flagellum.solver's Stepper, the
  simulator itself) follows the planar model's trajectory, stays in the plane, and the
  two agree to the solver's time-step error.
* The periodic orbit repeats (periodicity) and the planar model refuses what it cannot do.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from flagellum import SimulationConfig
from flagellum.config import ConfigError
from flagellum.planar import periodic_orbit, planar_rod
from flagellum.problem import build_stepper
from flagellum.rod.kirchhoff import joint_strains
from flagellum.stability.check import tilted_state


def config(**extra):
    base = dict(
        filament={"segments": 20, "spacing": 0.05, "radius": 0.01},
        fluid={"model": "rft"},
        driving={"S": [0, 0, 9.0], "A": [0, 0, 15.0], "k": [0, 0, 4 * math.pi]},
        time={"driving_time": "end"},
        solver={"tolerance": 1e-11},
    )
    base.update(extra)
    return SimulationConfig(**base)


@pytest.mark.parametrize("fluid", [{"model": "rft"}, {"model": "rpy"}])
def test_3d_solver_follows_the_planar_model(fluid):
    cfg = config(fluid=fluid)
    rod = planar_rod(cfg)
    orbit = periodic_orbit(rod, settle=1, max_periods=1)
    stepper = build_stepper(cfg)
    state = tilted_state(orbit, orbit.start, np.zeros(2 * rod.segments + 1))
    quarter = 0.25 * orbit.period
    steps = 400
    for k in range(1, steps + 1):
        state, _ = stepper.advance(state, orbit.start + quarter * k / steps)
    y = orbit.solution(orbit.start + quarter)
    k3 = joint_strains(state.quaternions, rod.spacing)
    planar = rod.curvature(y[2:])
    assert np.max(np.abs(state.positions[:, 2])) == 0.0  # exactly in the plane
    assert np.max(np.abs(k3[:, :2])) == 0.0
    assert np.max(np.abs(k3[:, 2] - planar)) < 1e-4 * np.max(np.abs(planar))
    assert np.max(np.abs(state.positions[:, :2] - rod.positions(y[:2], y[2:]))) < 1e-5 * rod.length


def test_dense_mobility_path_is_the_banded_one():
    """The mobility path (RPY's) given the local-drag blocks reproduces the banded solve."""
    from flagellum.hydro import RFT

    rod = planar_rod(config())
    dense = dataclasses.replace(rod, hydrodynamics=RFT(rod.radius, rod.viscosity, rod.spacing,
                                                       rod.length))
    rng = np.random.default_rng(2)
    s = np.arange(rod.segments) / rod.segments
    y = np.concatenate([[0.1, -0.3], 2.0 * np.sin(2 * np.pi * s) + 0.05 * rng.normal(size=s.size)])
    banded, full = rod.state(0.3 * rod.period, y), dense.state(0.3 * rod.period, y)
    assert np.max(np.abs(full.rate - banded.rate)) < 1e-12 * np.max(np.abs(banded.rate))
    assert np.allclose(full.constraint, banded.constraint, rtol=1e-12, atol=0)
    scale = np.abs(banded.torque).max()
    assert np.allclose(full.torque, banded.torque, rtol=1e-10, atol=1e-12 * scale)


@pytest.mark.slow
def test_periodic_orbit_repeats():
    rod = planar_rod(config())
    orbit = periodic_orbit(rod)
    assert orbit.periodicity < 1e-6
    start = rod.curvature(orbit.solution(orbit.start)[2:])
    end = rod.curvature(orbit.solution(orbit.start + orbit.period)[2:])
    assert np.max(np.abs(end - start)) < 1e-6 * np.max(np.abs(start))
    middle = rod.curvature(orbit.solution(orbit.start + 0.5 * orbit.period)[2:])
    assert np.max(np.abs(middle - start)) > 0.1 * np.max(np.abs(start))  # it does beat


@pytest.mark.parametrize("extra, key", [
    ({"fluid": {"model": "rft", "wall_height": 0.3}}, "wall_height"),
    ({"fluid": {"model": "rpy", "wall_height": 0.3}}, "wall_height"),
    ({"driving": {"S": [0, 0, 9.0], "A": [1.0, 0, 15.0], "k": [0, 0, 12.0]}}, "[driving]"),
    ({"filament": {"model": "cosserat", "shear_stiffness": 1e6}}, "[filament] model"),
    ({"filament": {"model": "cosserat", "shear_stiffness": 1e6, "axoneme_diameter": 0.1},
      "driving": {"law": "sliding_control"}}, "[driving] law"),
])
def test_planar_model_refuses(extra, key):
    with pytest.raises(ConfigError, match=key.replace("[", r"\[").replace("]", r"\]")):
        planar_rod(config(**extra))
