"""POD and spectral estimators on fields and signals with known answers."""

import numpy as np

from flagellum.analysis import pod as podmod
from flagellum.analysis import spectra as spec


def test_pod_of_travelling_wave_has_two_equal_modes():
    s = np.linspace(0, 1, 40)
    t = np.linspace(0, 10, 400, endpoint=False)
    field = 0.7 + 3.0 * np.cos(4 * np.pi * s[None, :] - 2 * np.pi * t[:, None])
    res = podmod.pod(field)
    np.testing.assert_allclose(res.mean, 0.7, atol=1e-12)
    np.testing.assert_allclose(res.variance_fraction[:2], 0.5, atol=0.02)  # closed s grid
    assert res.cumulative[1] > 1 - 1e-10
    np.testing.assert_allclose(res.variance_fraction.sum(), 1.0)
    np.testing.assert_allclose(podmod.reconstruct(res, 2), field, atol=1e-10)
    # orthonormal modes, uncorrelated coefficients
    np.testing.assert_allclose(res.modes[:2] @ res.modes[:2].T, np.eye(2), atol=1e-12)
    c = res.coefficients[:, :2]
    assert abs(c[:, 0] @ c[:, 1]) < 1e-8 * (c[:, 0] @ c[:, 0])
    # the limit-cycle phase advances once per period
    phase = res.phase()
    assert abs(abs(phase[-1] - phase[0]) / (2 * np.pi) - 10 * 399 / 400) < 0.02


def test_pod_of_standing_wave_has_one_mode_and_eigenvalues_are_covariance():
    rng = np.random.default_rng(0)
    s = np.linspace(0, 1, 30)
    t = np.arange(300) * 0.01
    field = np.sin(np.pi * s)[None, :] * np.cos(2 * np.pi * 3 * t)[:, None]
    field = field + 1e-3 * rng.standard_normal(field.shape)
    res = podmod.pod(field, n_modes=3)
    assert res.variance_fraction[0] > 0.99
    cov = np.cov(field, rowvar=False)
    np.testing.assert_allclose(res.eigenvalues[0], np.linalg.eigvalsh(cov)[-1], rtol=1e-10)
    assert res.modes.shape == (3, 30) and res.coefficients.shape == (300, 3)


def test_peak_frequency_is_accurate_for_ten_cycles():
    dt = 1 / 24
    t = np.arange(240) * dt
    for f0 in (0.93, 1.0, 1.37):
        x = np.sin(2 * np.pi * f0 * t + 0.4) + 0.3 * np.sin(2 * np.pi * 2 * f0 * t)
        f, p = spec.power_spectrum(x, dt)
        assert abs(spec.peak_frequency(f, p, fmin=0.1) / f0 - 1) < 2e-3


def test_linear_drift_does_not_leak_into_spectrum():
    dt = 0.05
    t = np.arange(400) * dt
    x = 50.0 * t + np.sin(2 * np.pi * 1.0 * t)
    f, p = spec.power_spectrum(x, dt)
    assert abs(spec.peak_frequency(f, p) - 1.0) < 5e-3


def test_harmonic_content_separates_subharmonics():
    dt = 1 / 32
    t = np.arange(32 * 12) * dt
    pure = np.cos(2 * np.pi * t) + 0.5 * np.cos(4 * np.pi * t)
    sub = pure + 0.6 * np.cos(2 * np.pi * t / 3)
    duration = t[-1] + dt
    f, p = spec.power_spectrum(pure, dt)
    h = spec.harmonic_content(f, p, 1.0, duration)
    assert h["subharmonic_fraction"] < 0.01
    assert h["harmonic_peaks"][:2] == [1, 2]
    f, p = spec.power_spectrum(sub, dt)
    h = spec.harmonic_content(f, p, 1.0, duration)
    expected = 0.36 / (1 + 0.25 + 0.36)  # power ratio of the 1/3 component
    assert abs(h["subharmonic_fraction"] - expected) < 0.05
    assert any(abs(x - 1 / 3) < 0.05 for x in h["subharmonic_peaks"])


def test_uniform_time_interpolates_uneven_frames():
    t = np.array([0.0, 0.1, 0.2, 0.35, 0.4, 0.5])
    x = 2.0 * t
    tu, xu = spec.uniform_time(t, x)
    np.testing.assert_allclose(np.diff(tu), 0.1)
    np.testing.assert_allclose(xu, 2.0 * tu)
    t2 = np.arange(5) * 0.1
    same, y = spec.uniform_time(t2, t2)
    assert same is t2 and y is t2
