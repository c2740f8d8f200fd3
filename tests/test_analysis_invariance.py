"""Results do not change under rigid rotation/translation of the data or a time shift."""

import numpy as np
import pytest

from flagellum.analysis import Trajectory, beat_report
from flagellum.analysis import synthetic as sy
from flagellum.rotations import matrix_to_quaternion, quaternion_to_matrix

FAST = {"n_cycles": 10, "frames_per_beat": 20, "n_points": 40}
SCALARS = [
    "beat_frequency",
    "swimming_speed",
    "roll_rate",
    "mean_curvature",
    "mean_abs_torsion",
    "out_of_plane",
    "repeatability",
    "subharmonic_fraction",
    "rocking_amplitude_deg",
    "head_oscillations_per_beat",
]


def _moved(traj: Trajectory, rot: np.ndarray, shift: np.ndarray) -> Trajectory:
    q = None
    if traj.quaternion is not None:
        q = matrix_to_quaternion(rot @ quaternion_to_matrix(traj.quaternion))
    return Trajectory(traj.time, traj.position @ rot.T + shift, q, dict(traj.attrs))


def _compare(a: dict, b: dict, rtol: float = 1e-3, atol: float = 1e-6) -> None:
    assert a["beat_type"] == b["beat_type"]
    for key in SCALARS:
        if a[key] is None:
            assert b[key] is None, key
        else:
            assert b[key] == pytest.approx(a[key], rel=rtol, abs=atol), key
    np.testing.assert_allclose(a["pod_variance"], b["pod_variance"], atol=1e-4)


@pytest.mark.parametrize(
    "make",
    [
        lambda: sy.rolling_planar_wave(roll=0.2, **FAST),
        lambda: sy.helical_wave(**FAST),
        lambda: sy.quasi_planar_wave(uneven=0.2, **FAST),
    ],
)
def test_rigid_rotation_and_translation(make):
    traj = make()
    base = beat_report(traj).to_dict()
    for seed in (1, 2):
        moved = _moved(traj, sy.random_rotation(seed), np.array([3.0, -7.0, 11.0]) * seed)
        _compare(base, beat_report(moved).to_dict())


def test_roll_sign_is_about_the_swimming_direction():
    # the synthetic roll is right-handed about +x and the swimmer moves along -x
    r = beat_report(sy.rolling_planar_wave(roll=0.2, **FAST)).to_dict()
    assert r["roll_rate"] == pytest.approx(-0.2, rel=1e-3)
    mirrored = beat_report(sy.rolling_planar_wave(roll=-0.2, **FAST)).to_dict()
    assert mirrored["roll_rate"] == pytest.approx(0.2, rel=1e-3)


def test_time_origin_shift():
    base = beat_report(sy.rolling_planar_wave(roll=0.2, **FAST)).to_dict()
    shifted = beat_report(sy.rolling_planar_wave(roll=0.2, time_offset=123.37, **FAST)).to_dict()
    _compare(base, shifted, rtol=5e-3, atol=0.01)  # sampled at other phases
    later = sy.rolling_planar_wave(roll=0.2, **FAST)
    later = Trajectory(later.time + 1e4, later.position, later.quaternion, dict(later.attrs))
    _compare(base, beat_report(later).to_dict())


def test_two_dimensional_rotation_and_translation():
    flat = sy.project_2d(sy.planar_wave(**FAST))
    c, s = np.cos(0.7), np.sin(0.7)
    rot = np.array([[c, -s], [s, c]])
    moved = Trajectory(flat.time, flat.position @ rot.T + [5.0, -2.0], None, dict(flat.attrs))
    _compare(beat_report(flat).to_dict(), beat_report(moved).to_dict())
