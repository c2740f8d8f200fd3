"""Bending and twist stiffness enter the linear out-of-plane operator each in its own place.

Out of the plane a planar state is perturbed by rolls ``α`` about the tangent ``d1`` (twist
strain ``δΩ1``, moment ``K_T δΩ1``) and tilts ``β`` out of the plane (bending strain ``δΩ2``,
moment ``K_B δΩ2``). Every other stability test has K_B = K_T, where swapping the two in
:class:`flagellum.stability.OutOfPlaneOperator` changes nothing (issue 31). Here
K_T / K_B = 2/3, the ratio ``1/(1 + ν)`` of an isotropic elastic rod of circular section
with Poisson ratio ν = 1/2 (incompressible), and:

* about the straight, undriven rod twist and out-of-plane bending decouple: the roll block
  of the operator is ``K_T/(ζ_r ΔL²)`` times the free-ended discrete Laplacian (rates
  ``K_T 4 sin²(nπ/2N)/(ζ_r ΔL²)``, the continuum ``K_T (nπ/L)²/ζ_r``), the bending block's
  rates are the free–free beam's ``K_B β_n⁴/(ζ⊥ L⁴)``, and each block is proportional to
  its own stiffness and independent of the other;
* at a driven, bent planar state the operator's linear response over an eighth of a beat
  equals the finite-difference linearisation of the full nonlinear 3D solver (whose joint
  moments are ``(K_T Ω1, K_B Ω2, K_B Ω3)``), started from the same state.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from flagellum import SimulationConfig
from flagellum.planar import PlanarRod, periodic_orbit, planar_rod
from flagellum.stability import OutOfPlaneOperator
from flagellum.stability.check import solver_response
from flagellum.stability.floquet import monodromy

BEAM = np.array([4.730040745, 7.853204624, 10.99560784])  # free–free β_n L
K_B = 1.0
K_T = 2.0 / 3.0  # 1/(1 + ν), ν = 1/2


def config(segments: int, radius: float, bending: float = K_B, twist: float = K_T,
           S: float = 9.0, A: float = 0.0, **extra) -> SimulationConfig:
    return SimulationConfig(
        filament={"segments": segments, "spacing": 1.0 / segments, "radius": radius,
                  "bending_stiffness": bending, "twist_stiffness": twist},
        fluid={"model": "rft"},
        driving={"S": [0, 0, S], "A": [0, 0, A], "k": [0, 0, 4 * math.pi]},
        **extra,
    )


def straight_operator(rod: PlanarRod) -> np.ndarray:
    """``J`` (2N + 1, 2N + 1) about the straight, undriven rod at rest."""
    state = rod.state(0.0, np.zeros(rod.segments + 2))
    assert np.all(state.moment == 0.0) and np.all(state.constraint == 0.0)
    return OutOfPlaneOperator(rod).matrix(state)


def blocks(j: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The roll block (α, α), the bending block ((z_1, β), (z_1, β)) and the two couplings."""
    roll = np.arange(1, n + 1)
    bend = np.concatenate([[0], np.arange(n + 1, 2 * n + 1)])
    return (j[np.ix_(roll, roll)], j[np.ix_(bend, bend)], j[np.ix_(roll, bend)],
            j[np.ix_(bend, roll)])


def neumann_laplacian(n: int) -> np.ndarray:
    """The free-ended second difference (n, n): ``α_{k+1} − 2α_k + α_{k−1}``, one neighbour at
    the ends (no moment beyond a free end)."""
    lap = -2.0 * np.eye(n) + np.eye(n, k=1) + np.eye(n, k=-1)
    lap[0, 0] = lap[-1, -1] = -1.0
    return lap


def test_straight_rod_twist_relaxes_with_the_twist_stiffness() -> None:
    """Roll block = K_T/(ζ_r ΔL²) × free-ended Laplacian, its rates the discrete twist modes
    (and within 0.4 % of the continuum K_T (nπ/L)²/ζ_r), decoupled from bending."""
    n = 50
    rod = planar_rod(config(n, 0.001))
    roll, _, roll_bend, bend_roll = blocks(straight_operator(rod), n)
    expected = K_T / (rod.rotational_drag * rod.spacing**2) * neumann_laplacian(n)
    scale = np.max(np.abs(expected))
    assert np.max(np.abs(roll - expected)) < 1e-10 * scale, \
        "the roll block is not K_T/(ζ_r ΔL²) × Laplacian"
    assert np.max(np.abs(roll_bend)) < 1e-12 * scale
    assert np.max(np.abs(bend_roll)) < 1e-12 * scale
    rates = np.sort(-np.linalg.eigvalsh(0.5 * (roll + roll.T)))[1:4]  # skip the rigid roll
    modes = np.arange(1, 4)
    discrete = K_T * 4 * np.sin(modes * np.pi / (2 * n)) ** 2 / (rod.rotational_drag
                                                                  * rod.spacing**2)
    assert rates == pytest.approx(discrete, rel=1e-9)
    continuum = K_T * (modes * np.pi / rod.length) ** 2 / rod.rotational_drag
    assert np.allclose(rates, continuum, rtol=0.004)


def test_straight_rod_bends_out_of_plane_with_the_bending_stiffness() -> None:
    """Bending-block rates: the free–free beam's K_B β_n⁴/(ζ⊥ L⁴) (to O(ΔL²), 0.7 % at
    N = 50); the block is proportional to K_B and does not change with K_T, and the roll block
    is proportional to K_T and does not change with K_B."""
    n = 50
    rod = planar_rod(config(n, 0.001))
    roll, bend, _, _ = blocks(straight_operator(rod), n)
    rates = np.sort(-np.linalg.eigvals(bend).real)
    assert np.all(np.abs(rates[:2]) < 1e-6 * rates[2])  # translation along e_z, tilt about e_y
    beam = K_B * BEAM**4 / (rod.normal_drag * rod.length**4)
    assert np.allclose(rates[2:5], beam, rtol=0.007), \
        f"out-of-plane bending rates {rates[2:5]} are not K_B β⁴/(ζ⊥L⁴) = {beam}"
    # each block scales with its own stiffness alone (exactly: the straight rod carries no
    # moment, constraint force or drag force that could enter)
    roll_tt, bend_tt, _, _ = blocks(straight_operator(planar_rod(config(n, 0.001, twist=K_B))),
                                    n)
    roll_bb, bend_bb, _, _ = blocks(straight_operator(planar_rod(config(n, 0.001,
                                                                        bending=2 * K_B))), n)
    assert np.max(np.abs(bend_tt - bend)) < 1e-12 * np.max(np.abs(bend))
    assert np.max(np.abs(roll_tt - (K_B / K_T) * roll)) < 1e-12 * np.max(np.abs(roll_tt))
    assert np.max(np.abs(bend_bb - 2 * bend)) < 1e-12 * np.max(np.abs(bend_bb))
    assert np.max(np.abs(roll_bb - roll)) < 1e-12 * np.max(np.abs(roll))


def test_linear_response_matches_the_nonlinear_solver_with_unequal_stiffnesses() -> None:
    """Driven (S = 9, A = 15, k = 4π, local drag), N = 12, K_T = 2/3 K_B: one beat from the
    straight rod, then a random out-of-plane perturbation propagated by the monodromy's
    fundamental matrix over 1/8 beat against the 3D solver's ±ε runs (BDF, 100 steps,
    tolerance 1e-11). Measured: 3.3e-5 relative (orbit rtol 1e-5 or 1e-8 alike); with the two
    stiffnesses swapped in the operator, 0.37."""
    cfg = config(12, 0.01, A=15.0, solver={"tolerance": 1e-11},
                 time={"driving_time": "end"})
    rod = planar_rod(cfg)
    # the linearisation holds along any planar trajectory: one period after a settling one
    orbit = periodic_orbit(rod, settle=1, max_periods=1, rtol=1e-5)
    assert np.ptp(orbit.state(orbit.start).angle) > 1.0  # a bent state
    mono = monodromy(orbit, 40)
    y0 = np.random.default_rng(5).normal(size=2 * rod.segments + 1)
    eighth = 5  # mono.times[5]: an eighth of a period
    linear = mono.fundamental[eighth] @ y0
    fd = solver_response(cfg, orbit, y0, mono.times[eighth] - orbit.start, steps=100)
    error = np.linalg.norm(fd - linear) / np.linalg.norm(linear)
    assert error < 1e-4, f"linear response off the 3D solver's by {error:.3g} (relative)"
