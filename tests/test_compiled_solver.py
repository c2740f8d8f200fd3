"""The compiled Broyden iteration against the Python one, and the stepper's extension points.

The compiled kernel (:mod:`flagellum.solver.compiled`) must take exactly the iterates of
:func:`flagellum.solver.broyden.bad_broyden` for free-space RPY (same kernels, same BLAS
and LAPACK calls), and agree to the solver tolerance above a wall (the image terms,
compiled inside the kernel, differ from the standalone ones by an ulp) and for RFT (whose
O(N) product sums in another order than the dense one). Objects the compiled path does
not know (a new force, a new driving) must take the Python path and act.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from flagellum.config import SimulationConfig
from flagellum.forces import ExternalForce, StericRepulsion
from flagellum.hydro import RFT
from flagellum.problem import build_forces, build_rod, build_stepper, initial_state
from flagellum.solver.compiled import CompiledBroyden
from flagellum.solver.control import FixedSteps
from flagellum.solver.stepper import Stepper


def config(model: str, wall: bool, tensors: str = "swan-brady") -> SimulationConfig:
    fluid = {"model": model, "tensors": tensors, **({"wall_height": 0.5} if wall else {})}
    return SimulationConfig(
        filament={"segments": 12, "radius": 1 / 24, "spacing": 1 / 12},
        fluid=fluid, driving={"S": [0, 0, 9], "A": [0, 0, 15], "k": [0, 0, 4 * math.pi]},
        time={"beat_cycles": 1})


def run(cfg: SimulationConfig, compiled: bool, steps: int = 40):
    stepper = build_stepper(cfg)
    if not compiled:
        stepper.compiled = None
    grid = FixedSteps.from_config(cfg)
    state = initial_state(cfg)
    iterations = []
    for k in range(1, steps + 1):
        state, report = stepper.advance(state, grid.time(k))
        iterations.append(report.iterations)
    return stepper, state, iterations


@pytest.mark.parametrize("tensors", ["swan-brady", "authors"])
def test_compiled_rpy_takes_the_python_iterates_exactly(tensors):
    cfg = config("rpy", False, tensors)
    fast, a, ia = run(cfg, True)
    slow, b, ib = run(cfg, False)
    assert fast.compiled is not None and slow.compiled is None
    assert ia == ib
    np.testing.assert_array_equal(a.positions, b.positions)
    np.testing.assert_array_equal(a.constraint_forces, b.constraint_forces)
    assert fast.inverse.count == slow.inverse.count


@pytest.mark.parametrize(("model", "wall", "tensors"),
                         [("rft", False, "swan-brady"), ("rft", True, "swan-brady"),
                          ("rpy", True, "swan-brady"), ("rpy", True, "authors")])
def test_compiled_agrees_to_the_tolerance(model, wall, tensors):
    cfg = config(model, wall, tensors)
    _, a, ia = run(cfg, True)
    _, b, ib = run(cfg, False)
    # two converged solutions of the same steps: apart by about the residual tolerance
    assert np.abs(a.positions - b.positions).max() < 100 * cfg.solver.tolerance * cfg.length
    assert abs(sum(ia) - sum(ib)) <= 0.1 * sum(ib)


class UniformForce:
    """A constant force on every segment (an external force the compiled path does not know)."""

    def __init__(self, force) -> None:
        self.force = np.asarray(force, dtype=float)

    def add(self, positions, frames, force_torque) -> None:
        force_torque[:, :3] += self.force


def test_a_new_external_force_is_one_class_and_acts():
    """A straight, undriven rod in RFT pushed normal to itself sinks at F/C_n (known answer)."""
    cfg = SimulationConfig(
        filament={"segments": 10, "radius": 0.01, "spacing": 0.1},
        fluid={"model": "rft"}, driving={"S": [0, 0, 0], "A": [0, 0, 0], "k": [0, 0, 0]},
        initial={"perturbation": 0.0}, time={"dt": 1e-3, "steps": 5})
    push = UniformForce([0.0, 0.0, -2.0])
    assert isinstance(push, ExternalForce)
    rod = build_rod(cfg)
    hydro = RFT(0.01, 1.0, 0.1, 1.0)
    base = build_stepper(cfg)
    stepper = Stepper(rod, hydro, base.driving, viscosity=1.0, tolerance=1e-10,
                      max_iterations=50, max_retries=2, local_hydrodynamics=hydro,
                      forces=[*build_forces(cfg), push])
    assert stepper.compiled is None  # an unknown force: the Python iteration
    state = initial_state(cfg)
    start = state.positions.copy()
    for k in range(1, 6):
        state, _ = stepper.advance(state, k * 1e-3)
    lg = math.log(0.09 * 1.0 / 0.01)
    inv_cn = (lg + 0.5) / (4 * math.pi * 1.0 * 0.1)
    np.testing.assert_allclose(state.positions[:, 2] - start[:, 2], -2.0 * inv_cn * 5e-3,
                               rtol=1e-6)
    np.testing.assert_allclose(state.positions[:, :2], start[:, :2], atol=1e-9)


def test_compiled_path_only_for_built_in_models():
    cfg = config("rpy", False)
    stepper = build_stepper(cfg)
    r = stepper.residual
    assert CompiledBroyden.build(r, stepper.hydrodynamics, []) is not None
    assert CompiledBroyden.build(r, stepper.hydrodynamics, [StericRepulsion(0.1, 1.0)]) \
        is not None
    assert CompiledBroyden.build(r, stepper.hydrodynamics, [UniformForce([0, 0, 1])]) is None

    class MyRPY(type(stepper.hydrodynamics)):
        """A subclass may change the physics: not compiled."""

    assert CompiledBroyden.build(r, MyRPY(1 / 24, 1.0), []) is None
