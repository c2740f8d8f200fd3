"""The out-of-plane growth rate per beat (flagellum.analysis.growth) on known histories."""

from __future__ import annotations

import numpy as np
import pytest

from flagellum.analysis.growth import growth_rate, out_of_plane_growth

PER_BEAT = 20


def centrelines(rate: float, beats: int, z0: float = 1e-6) -> np.ndarray:
    """A planar travelling wave in the x-y plane whose z-bend grows as exp(rate · beat)."""
    t = np.arange(1 + beats * PER_BEAT) / PER_BEAT  # in beats
    s = np.linspace(0.0, 1.0, 30)
    pos = np.zeros((t.size, s.size, 3))
    pos[:, :, 0] = s
    pos[:, :, 1] = 0.1 * np.sin(2 * np.pi * (s[None, :] - t[:, None]))
    pos[:, :, 2] = z0 * np.exp(rate * t)[:, None] * np.cos(np.pi * s)[None, :]
    return pos


@pytest.mark.parametrize("rate", [0.3, -0.2])
def test_exponential_growth_and_decay_are_measured(rate):
    g = out_of_plane_growth(centrelines(rate, 12), 1.0, PER_BEAT)
    assert g["growth_trend"] == ("grows" if rate > 0 else "decays")
    assert g["growth_per_beat"] == pytest.approx(rate, rel=1e-3)
    assert len(g["extent_per_beat"]) == 12


def test_the_fit_stops_where_the_extent_leaves_the_linear_window():
    # grows by e^2 a beat from 1e-6, beyond 1e-3 after 4 beats; the nonlinear beat that
    # follows comes back inside the window: those beats are not part of the linear phase
    ext = np.concatenate([1e-6 * np.exp(2.0 * np.arange(4)), [3e-3, 5e-4, 2e-4, 5e-4]])
    rate, trend = growth_rate(ext)
    assert trend == "grows" and rate == pytest.approx(2.0, rel=1e-9)


def test_bounds_when_no_linear_phase_is_seen():
    assert growth_rate(np.array([1e-6, 1e-10, 1e-10, 1e-10])) == (
        pytest.approx(np.log(1e-4)), "decays within a beat")
    assert growth_rate(np.array([1e-6, 1e-2, 1e-2, 1e-2])) == (None, "3D within a beat")
    assert growth_rate(np.array([1e-6])) == (None, "too short")
    # beat 0 is below the window too: a ratio of two noise values is no bound on anything
    assert growth_rate(np.array([1e-9, 1.4e-9, 1e-9, 2e-9])) == (None, "decays within a beat")


def test_frames_after_a_blow_up_are_left_out():
    pos = centrelines(0.3, 12)
    pos[200:] = np.nan
    g = out_of_plane_growth(pos, 1.0, PER_BEAT)
    assert len(g["extent_per_beat"]) == 9
    assert g["growth_per_beat"] == pytest.approx(0.3, rel=1e-3)
