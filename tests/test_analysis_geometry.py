"""Centreline geometry against analytic curves: Frenet kappa/tau, 2D curvature, Omega."""

import numpy as np
import pytest

from flagellum.analysis import geometry as geo
from flagellum.analysis import synthetic as sy
from flagellum.rotations import matrix_to_quaternion, quaternion_to_matrix


@pytest.fixture(scope="module")
def helix():
    # kappa = 8, tau = 4 (1/L), turning about an oblique axis while translating
    return sy.rigid_helix(
        8.0,
        4.0,
        n_frames=40,
        duration=5.0,
        rotation=sy.random_rotation(3),
        translation=(2.0, -1.0, 0.5),
    )


def test_rigid_helix_frenet_within_one_percent(helix):
    cl = geo.fit_centreline(helix.position)
    kappa, tau = geo.frenet(cl)
    inner = geo.interior_mask(cl.s)
    assert np.max(np.abs(kappa[:, inner] / 8.0 - 1)) < 0.01
    assert np.max(np.abs(tau[:, inner] / 4.0 - 1)) < 0.01


def test_rigid_helix_uneven_spacing_and_handedness():
    left = sy.rigid_helix(6.0, -3.0, n_frames=8, uneven=0.35, seed=5)
    cl = geo.fit_centreline(left.position)
    kappa, tau = geo.frenet(cl)
    inner = geo.interior_mask(cl.s)
    assert left.quaternion is None
    # gaps of up to 1.7 spacings cost some accuracy in the third derivative
    assert np.max(np.abs(kappa[:, inner] / 6.0 - 1)) < 0.01
    assert np.max(np.abs(tau[:, inner] / -3.0 - 1)) < 0.02  # left-handed: negative torsion


def test_material_curvatures_of_helix_are_twist_and_binormal_curvature(helix):
    omega, s_mid = geo.material_curvatures(helix.quaternion, helix.position)
    assert omega.shape == (helix.n_frames, helix.n_points - 1, 3)
    # the helix is a smooth curve sampled every Δs (not the simulator's chain): the
    # chain's strain reads it low by ≈ |Omega|²Δs²/12 + θ²/96 = 2.6e-3 at Δs = L/46
    np.testing.assert_allclose(omega[..., 0], 4.0, rtol=4e-3)  # Omega1 = twist = tau
    np.testing.assert_allclose(omega[..., 1], 0.0, atol=1e-6)
    np.testing.assert_allclose(omega[..., 2], 8.0, rtol=4e-3)  # Omega3 = kappa (d3 = b)
    assert s_mid[0] > 0 and s_mid[-1] < 1.0


def test_planar_wave_has_zero_torsion_and_omega3_is_signed_curvature():
    tr = sy.planar_wave(n_cycles=1, frames_per_beat=8, rotation=sy.random_rotation(1))
    cl = geo.fit_centreline(tr.position)
    kappa, tau = geo.frenet(cl)
    assert np.max(np.abs(tau)) < 1e-6 * np.max(kappa)
    plane = geo.beat_plane(cl.r)
    assert np.max(plane.flatness) < 1e-8
    signed = geo.projected_curvature(cl, plane.normal)
    np.testing.assert_allclose(np.abs(signed), kappa, atol=1e-6 * kappa.max())
    # the material Omega3 is the same signed curvature (up to the plane's orientation)
    omega, s_mid = geo.material_curvatures(tr.quaternion, tr.position)
    interp = np.array([np.interp(s_mid, cl.s, row) for row in signed])
    sign = np.sign(np.sum(interp * omega[..., 2]))
    np.testing.assert_allclose(sign * interp, omega[..., 2], atol=0.02 * kappa.max())
    expected = 6.0 * np.cos(2 * np.pi * s_mid[None, :] - 2 * np.pi * tr.time[:, None])
    np.testing.assert_allclose(omega[..., 2], expected, atol=0.005 * 6.0)


def test_signed_curvature_of_circles_2d():
    theta = np.linspace(0, 1.5 * np.pi, 60)
    ccw = np.stack([2 * np.cos(theta), 2 * np.sin(theta)], axis=-1)[None]
    cl = geo.fit_centreline(np.concatenate([ccw, ccw[:, ::-1]]))
    k = geo.signed_curvature_2d(cl)
    np.testing.assert_allclose(k[0], 0.5, rtol=1e-4)
    np.testing.assert_allclose(k[1], -0.5, rtol=1e-4)
    kappa, tau = geo.frenet(cl)
    assert tau is None
    np.testing.assert_allclose(kappa, 0.5, rtol=1e-4)


def test_tangent_angle_of_planar_wave_is_integral_of_curvature():
    tr = sy.project_2d(sy.planar_wave(n_cycles=1, frames_per_beat=6))
    cl = geo.fit_centreline(tr.position)
    psi = geo.tangent_angle(cl)
    k = geo.signed_curvature_2d(cl)
    dpsi = np.gradient(psi, cl.s, axis=1)
    np.testing.assert_allclose(dpsi[:, 3:-3], k[:, 3:-3], atol=0.05 * np.abs(k).max())
    np.testing.assert_allclose(psi.mean(axis=1), 0.0, atol=1e-12)


def test_torsion_regularised_where_curvature_vanishes():
    # a planar wave with a tiny out-of-plane wobble: at its inflection points the
    # Frenet torsion is ill-defined; the regularised one must stay bounded
    def curv(s, t):
        out = np.zeros(np.broadcast_shapes(s.shape, t.shape) + (3,))
        out[..., 2] = 6.0 * np.cos(2 * np.pi * s - 2 * np.pi * t)
        out[..., 1] = 0.01 * np.sin(6 * np.pi * s)
        return out

    tr = sy.custom_wave(curv, n_cycles=1, frames_per_beat=8)
    cl = geo.fit_centreline(tr.position)
    kappa, tau = geo.frenet(cl, torsion_eps=0.05)
    eps = 0.05 * np.median(kappa[:, geo.interior_mask(cl.s)])
    # |tau_reg| <= |(r'xr'').r'''| / eps**2 / |r'|^6 = bounded; check against the bound
    cr = np.cross(cl.dr, cl.ddr)
    bound = np.abs(np.sum(cr * cl.dddr, axis=-1)) / (eps**2 * np.linalg.norm(cl.dr, axis=-1) ** 6)
    assert np.all(np.abs(tau) <= bound * (1 + 1e-9))
    assert np.all(np.isfinite(tau))
    _, tau_raw = geo.frenet(cl, torsion_eps=0.0)
    assert np.max(np.abs(tau_raw)) > np.max(np.abs(tau))


def test_frenet_invariant_under_rigid_motion():
    tr = sy.helical_wave(n_cycles=1, frames_per_beat=5)
    rot = sy.random_rotation(11)
    moved = tr.position @ rot.T + np.array([1.0, 2.0, -3.0])
    k1, t1 = geo.frenet(geo.fit_centreline(tr.position))
    k2, t2 = geo.frenet(geo.fit_centreline(moved))
    np.testing.assert_allclose(k1, k2, rtol=1e-6, atol=1e-8)
    np.testing.assert_allclose(t1, t2, rtol=1e-5, atol=1e-6)


def test_noise_estimate_and_smoothing():
    clean = sy.planar_wave(n_cycles=1, frames_per_beat=10)
    noisy = sy.planar_wave(n_cycles=1, frames_per_beat=10, noise=0.003, seed=2)
    assert geo.estimate_noise(clean.position) < 1e-5
    sigma = geo.estimate_noise(noisy.position)
    assert 0.5 * 0.003 < sigma < 1.5 * 0.003
    cl = geo.fit_centreline(noisy.position)
    assert cl.smoothed and not geo.fit_centreline(clean.position).smoothed
    ref = geo.fit_centreline(clean.position)
    inner = geo.interior_mask(cl.s)
    err = np.sqrt(np.mean((np.abs(geo.frenet(cl)[0]) - geo.frenet(ref)[0])[:, inner] ** 2))
    assert err < 0.15 * np.sqrt(np.mean(geo.frenet(ref)[0] ** 2))


def test_quaternion_round_trip():
    rot = np.stack([sy.random_rotation(i) for i in range(5)])
    q = matrix_to_quaternion(rot)
    np.testing.assert_allclose(np.linalg.norm(q, axis=-1), 1.0)
    np.testing.assert_allclose(quaternion_to_matrix(q), rot, atol=1e-12)
    np.testing.assert_allclose(quaternion_to_matrix([1.0, 0, 0, 0]), np.eye(3))


def test_inextensible_synthetic_waveforms():
    for gen in (sy.planar_wave, sy.helical_wave, sy.complex_wave):
        tr = gen(n_cycles=1, frames_per_beat=4)
        length = geo.fit_centreline(tr.position).length
        np.testing.assert_allclose(length, 1.0, rtol=2e-3)


def test_principal_extents_of_an_ellipse_in_a_tilted_plane():
    """Points evenly spread in angle on an ellipse with semi-axes a, b: RMS extents
    a/√2, b/√2 and 0, whatever the plane's orientation and position; a line has one."""
    a, b = 3.0, 1.2
    phi = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    ellipse = np.stack([a * np.cos(phi), b * np.sin(phi), np.zeros_like(phi)], axis=1)
    frames = np.stack([ellipse @ sy.random_rotation(i).T + [i, -2.0, 5.0] for i in range(3)])
    sigma = geo.principal_extents(frames)
    np.testing.assert_allclose(sigma[:, 0], a / np.sqrt(2), rtol=1e-12)
    np.testing.assert_allclose(sigma[:, 1], b / np.sqrt(2), rtol=1e-12)
    assert np.abs(sigma[:, 2]).max() < 1e-12
    line = np.linspace(0, 1, 11)[:, None] * np.array([[1.0, 2.0, 2.0]])
    s_line = geo.principal_extents(line[None])[0]
    assert s_line[0] == pytest.approx(3 * np.std(np.linspace(0, 1, 11)), rel=1e-12)
    assert np.abs(s_line[1:]).max() < 1e-12
