"""Physics the oracle cannot see: the steric law, the stiffnesses, the scalings.

Every oracle run has K_B = K_T = μ = 1 and no contact, so a steric force of the wrong
size or power, or K_B and K_T swapped, would pass it.
"""

from __future__ import annotations

import numpy as np
import pytest

from flagellum import SimulationConfig, simulate
from flagellum.problem import build_rod
from flagellum.rod import joint_strains
from flagellum.rod.kirchhoff import RodParameters, segment_forces


def small(**sections) -> SimulationConfig:
    base = {"filament": {"segments": 20, "radius": 0.025, "spacing": 0.05},
            "fluid": {"model": "rft"}, "initial": {"perturbation": 0.0}}
    for key, value in sections.items():
        base[key] = {**base.get(key, {}), **value}
    return SimulationConfig(**base)


def steric_forces(rod: RodParameters, positions: np.ndarray) -> np.ndarray:
    """Force and torque (N, 6) of ``segment_forces`` with no strain, moments or λ."""
    n = positions.shape[0]
    quats = np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))
    frames = np.tile(np.eye(3), (n, 1, 1))
    out = np.empty((n, 6))
    segment_forces(quats, frames, positions, np.zeros((n - 1, 3)), np.zeros((n - 1, 3)),
                   rod.spacing, rod.radius, rod.bending_stiffness, rod.twist_stiffness,
                   rod.steric_strength, out)
    return out


@pytest.mark.parametrize("gap", [1.8, 1.95, 2.0, 2.1, 2.19])
def test_steric_force_follows_the_documented_law(gap):
    """Segments 0 and 3 at distance ``gap · a``, the others far away: the force on 0 is
    ``f_s ((χ − d²)/(χ − 4a²))³ (r_0 − r_3)``, ``χ = 1.21 (2a)²``, ``f_s = 100 K_B/L²``,
    equal and opposite on 3, nothing else, no torque."""
    a, kb = 0.025, 2.5
    rod = build_rod(small(filament={"segments": 4, "bending_stiffness": kb,
                                    "twist_stiffness": 0.7}))
    assert rod.steric_strength == pytest.approx(100 * kb / rod.length**2, rel=1e-15)
    direction = np.array([0.6, -0.48, 0.64])
    p = np.array([[0.0, 0.0, 0.0], [5.0, 0.0, 0.0], [5.0, 5.0, 0.0], [0.0, 0.0, 0.0]])
    p[3] = gap * a * direction
    ft = steric_forces(rod, p)
    chi = 1.21 * 4 * a * a
    d2 = (gap * a) ** 2
    want = 100 * kb / rod.length**2 * ((chi - d2) / (chi - 4 * a * a)) ** 3 * (p[0] - p[3])
    np.testing.assert_allclose(ft[0, :3], want, rtol=1e-12)
    np.testing.assert_allclose(ft[3, :3], -want, rtol=1e-12)
    np.testing.assert_array_equal(ft[1:3], 0.0)
    np.testing.assert_array_equal(ft[:, 3:], 0.0)


def test_steric_force_is_zero_beyond_its_range_and_between_neighbours():
    rod = build_rod(small(filament={"segments": 4}))
    a = rod.radius
    p = np.array([[0.0, 0.0, 0.0], [1.5 * a, 0.0, 0.0], [5.0, 5.0, 0.0], [-2.21 * a, 0, 0]])
    # 0-1 neighbours overlap (no force), 0-3 just beyond sqrt(χ) = 2.2 a
    np.testing.assert_array_equal(steric_forces(rod, p), 0.0)


def test_steric_force_keeps_a_closing_arc_from_passing_through_itself():
    """A constant moment of A = 8 bends the rod into more than a full circle (radius L/8,
    circumference 0.79 L): without the steric force its ends would cross. With it the
    closest non-neighbours settle in contact, a little inside sqrt(χ) = 2.2a: the law's
    equilibrium there has w³ ∝ 1/f_s (w = (χ − d²)/(χ − 4a²)): d = 0.991 (2a) measured,
    so 0.961 (2a) with f_s halved and 1.014 (2a) with it doubled."""
    cfg = small(driving={"S": [0, 0, 0.0], "A": [0, 0, 8.0], "k": [0, 0, 0.0]},
                time={"dt": 0.01, "steps": 100}, output={"every": 50})
    ds = simulate(cfg)
    assert ds.attrs["status"] == "completed"
    p = ds.position.values[-1]
    d = np.linalg.norm(p[:, None] - p[None], axis=-1)
    n = p.shape[0]
    apart = np.abs(np.arange(n)[:, None] - np.arange(n)[None]) >= 2
    closest = d[apart].min() / (2 * cfg.filament.radius)
    assert 0.98 < closest < 1.0, closest


def twist_run(kb: float, kt: float, mu: float, steps: int, dt: float):
    cfg = small(filament={"bending_stiffness": kb, "twist_stiffness": kt},
                fluid={"viscosity": mu},
                driving={"S": [0.0, 0, 0], "A": [1e-3, 0, 0], "k": [0.0, 0, 0]},
                time={"dt": dt, "steps": steps}, output={"every": 1},
                solver={"tolerance": 1e-13, "max_iterations": 200})
    return cfg, simulate(cfg)


def test_twist_relaxes_at_the_analytic_rate_and_to_minus_a_kb_over_kt():
    """A constant active twisting moment A K_B/L on a straight RFT rod, K_T ≠ K_B. The rod
    only spins about its axis, each segment with drag ζ = 8πμa³, so the joint twists obey
    a discrete diffusion: the steady twist is Ω1 = −A K_B/(K_T L), approached at the
    slowest rate λ = (4 K_T/(ζ ΔL)) sin²(π/(2N)); BDF2 of step h multiplies that mode
    by its principal root z per step, 3z²/2 − 2z + 1/2 = −λ h z²."""
    kb, kt, mu, dt = 2.0, 0.3, 1.5, 2e-4
    cfg, ds = twist_run(kb, kt, mu, steps=60, dt=dt)
    a, dl, n = cfg.filament.radius, cfg.filament.spacing, cfg.filament.segments
    omega1 = np.array([joint_strains(q, dl)[:, 0] for q in ds.quaternion.values])
    steady = -1e-3 * kb / (kt * cfg.length)
    rate = 4 * kt / (8 * np.pi * mu * a**3 * dl) * np.sin(np.pi / (2 * n)) ** 2
    z = max(np.roots([1.5 + rate * dt, -2.0, 0.5]).real)
    # late in the run only the slowest mode is left: (Ω(t+h) − Ω∞)/(Ω(t) − Ω∞) = z
    dev = omega1 - steady
    measured = dev[-1, n // 2] / dev[-2, n // 2]
    assert measured == pytest.approx(z, rel=1e-3), (measured, z)
    long_cfg, long = twist_run(kb, kt, mu, steps=400, dt=2e-3)
    final = np.array(joint_strains(long.quaternion.values[-1], dl))
    np.testing.assert_allclose(final[:, 0], steady, rtol=1e-6)
    assert np.abs(final[:, 1:]).max() < 1e-12


@pytest.mark.parametrize("scale", ["viscosity", "bending_stiffness"])
def test_doubling_mu_or_kb_rescales_time(scale):
    """Forces and active moments are ∝ K_B and the mobility ∝ 1/μ, so a beat with μ
    doubled is the same beat at twice the time (K_B doubled: at half the time), frame
    for frame, when the steps scale with it. K_T does not enter a planar beat."""
    base = {"driving": {"S": [0, 0, 4.0], "A": [0, 0, 8.0], "k": [0, 0, 2 * np.pi]},
            "time": {"steps_per_beat": 40, "beat_cycles": 0.5}, "output": {"every": 5},
            "solver": {"tolerance": 1e-12, "max_iterations": 400}}
    one = simulate(small(**base))
    section = "fluid" if scale == "viscosity" else "filament"
    other = simulate(small(**base, **{section: {scale: 2.0}}))
    factor = 2.0 if scale == "viscosity" else 0.5
    np.testing.assert_allclose(other.time.values, factor * one.time.values, rtol=1e-12)
    np.testing.assert_allclose(other.position.values, one.position.values, atol=1e-9)
    assert np.ptp(one.position.values[-1][:, 1]) > 0.05  # it did bend
