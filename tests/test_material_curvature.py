"""The analysis's material curvatures are the simulator's own discrete strain.

The simulator's joint strain is ``vec[2 q_mid^* (q_{n+1} − q_n)] / ΔL``, i.e.
``(4/ΔL) sin(θ/4) e`` for a relative rotation ``θ e``, and its centres are ``ΔL cos(φ/2)``
apart. A chain built with a prescribed strain (through the simulator's own robot arm)
must read back that strain to round-off, at any curvature a beat reaches.
"""

from __future__ import annotations

import numpy as np
import pytest

from flagellum import SimulationConfig, simulate
from flagellum.analysis import geometry as geo
from flagellum.analysis import synthetic as sy
from flagellum.rod.kirchhoff import joint_strains, place_segments
from flagellum.rotations import matrix_to_quaternion, quaternion_product

SEGMENTS = 50
SPACING = 0.02  # L = 1


def chain(strain: np.ndarray, rotation: np.ndarray, spacing: float = SPACING) -> tuple:
    """Orientations (N, 4) and centres (N, 3) of a chain whose every joint has ``strain``.

    ``strain`` (3,) is (Omega1, Omega2, Omega3) in 1/length; the relative rotation of
    each joint is ``θ e`` with ``(4/ΔL) sin(θ/4) = |strain|``.
    """
    norm = np.linalg.norm(strain)
    theta = 4.0 * np.arcsin(norm * spacing / 4.0)
    axis = strain / norm
    step = np.concatenate([[np.cos(theta / 2)], np.sin(theta / 2) * axis])
    q = np.empty((SEGMENTS, 4))
    q[0] = matrix_to_quaternion(rotation)
    for n in range(SEGMENTS - 1):
        q[n + 1] = quaternion_product(q[n], step)
    positions = np.empty((SEGMENTS, 3))
    quats = np.empty_like(q)
    place_segments(np.array([0.3, -0.2, 0.1]), np.zeros((SEGMENTS, 3)), q, spacing, quats,
                   np.empty((SEGMENTS, 3, 3)), positions)
    return quats, positions


@pytest.mark.parametrize("kappa", [5.0, 15.0, 30.0])
def test_exact_discrete_arc_reads_its_curvature(kappa):
    q, r = chain(np.array([0.0, 0.0, kappa]), sy.random_rotation(7))
    omega, s_mid = geo.material_curvatures(q[None], r[None])
    np.testing.assert_allclose(omega[0, :, 2], kappa, rtol=1e-6)
    np.testing.assert_allclose(omega[0, :, :2], 0.0, atol=1e-6 * kappa)
    # midpoints of joints n = 1 … N−1 at arclength (n − 1/2) ΔL from the head centre
    np.testing.assert_allclose(s_mid, SPACING * (np.arange(SEGMENTS - 1) + 0.5), rtol=1e-9)


@pytest.mark.parametrize("twist, kappa", [(4.0, 8.0), (-10.0, 20.0), (12.0, 30.0)])
def test_exact_discrete_helix_reads_twist_and_curvature(twist, kappa):
    strain = np.array([twist, 0.3 * kappa, kappa])
    q, r = chain(strain, sy.random_rotation(11))
    omega, _ = geo.material_curvatures(q[None], r[None])
    np.testing.assert_allclose(omega[0], np.broadcast_to(strain, omega[0].shape),
                               rtol=1e-6, atol=1e-6 * np.abs(strain).max())
    np.testing.assert_allclose(geo.segment_spacing(q[None], r[None]), SPACING, rtol=1e-9)


def test_random_chain_matches_the_simulators_strain():
    """Any chain, not only constant strain: the analysis and the rod's own kernel agree."""
    rng = np.random.default_rng(3)
    u = rng.normal(scale=0.3, size=(SEGMENTS, 3))  # up to ~45 degrees a joint
    q = np.empty((SEGMENTS, 4))
    r = np.empty((SEGMENTS, 3))
    start = np.tile([1.0, 0.0, 0.0, 0.0], (SEGMENTS, 1))
    place_segments(np.zeros(3), u, start, SPACING, q, np.empty((SEGMENTS, 3, 3)), r)
    omega, _ = geo.material_curvatures(q[None], r[None])
    np.testing.assert_allclose(omega[0], joint_strains(q, SPACING), rtol=1e-9, atol=1e-9)


def test_simulated_constant_moment_arc_has_curvature_minus_a():
    """A constant active moment A K_B/L along d3 relaxes to the arc Omega3 = −A/L."""
    a = 5.0  # an arc of 5 radians; κΔL = 0.25
    cfg = SimulationConfig(
        filament={"segments": 20, "radius": 0.025, "spacing": 0.05},
        fluid={"model": "rft"},
        driving={"S": [0, 0, 0.0], "A": [0, 0, a], "k": [0, 0, 0.0]},
        time={"dt": 0.02, "steps": 100},  # relaxed to 1e-8 by t = 1
        output={"every": 50},
        initial={"perturbation": 0.0},
    )
    ds = simulate(cfg)
    assert ds.attrs["status"] == "completed"
    omega, _ = geo.material_curvatures(ds.quaternion.values, ds.position.values)
    np.testing.assert_allclose(omega[-1, :, 2], -a / cfg.length, rtol=1e-6)
    np.testing.assert_allclose(omega[-1, :, :2], 0.0, atol=1e-6 * a)
