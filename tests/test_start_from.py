"""``[initial] start_from``: starting a run from a frame of an earlier one (continuation)."""

from __future__ import annotations

import math
import subprocess
import sys

import h5py
import numpy as np
import pytest

from flagellum import SimulationConfig, simulate
from flagellum.config import ConfigError, config_from_toml
from flagellum.problem import initial_state
from flagellum.simulation import run
from flagellum.store import read_run

DRIVE = {"S": [0.0, 0.0, 7.0], "A": [0.0, 0.0, 10.0], "k": [0.0, 0.0, 2 * math.pi]}
BDF2 = {"order": 2}  # the restart's kick is largest with the BDF2's backward-Euler start


@pytest.fixture(scope="module")
def earlier(tmp_path_factory):
    """A completed two-beat run file."""
    path = tmp_path_factory.mktemp("start") / "earlier.nc"
    cfg = SimulationConfig(driving=DRIVE, time={"beat_cycles": 2, **BDF2}, output={"per_beat": 20})
    assert run(cfg, path).status == "completed"
    frames = read_run(path)[0]
    return path, frames["position"], frames["quaternion"]


def config(path, beats=1.0, time=BDF2, **initial):
    return SimulationConfig(driving=DRIVE, time={"beat_cycles": beats, **time},
                            output={"per_beat": 20}, initial={"start_from": str(path), **initial})


@pytest.mark.parametrize("frame", [None, -1, 5, -3])
def test_run_starts_exactly_at_the_chosen_frame(earlier, frame):
    path, pos, quat = earlier
    extra = {} if frame is None else {"start_frame": frame}
    state = initial_state(config(path, perturbation=0.0, **extra))
    i = -1 if frame is None else frame
    np.testing.assert_allclose(state.positions, pos[i], atol=1e-12)
    np.testing.assert_allclose(state.quaternions, quat[i], atol=1e-12)


def test_continuing_a_run_follows_the_uninterrupted_one(earlier, tmp_path):
    """Two beats, then one more from the last frame, against three beats in one go: the
    restart (backward Euler, no history) is a small kick that the limit cycle absorbs
    (BDF2), or a far smaller one (BDF3, which starts in parts of its first step)."""
    path, pos, _ = earlier
    full = simulate(SimulationConfig(driving=DRIVE, time={"beat_cycles": 3, **BDF2},
                                     output={"per_beat": 20}))
    cont = simulate(config(path, perturbation=0.0))
    diff = np.abs(full.position.values[40:] - cont.position.values).max(axis=(1, 2))
    assert diff[0] < 1e-12
    assert diff[-1] < 2e-4
    assert diff[-1] < diff[1:4].max() / 3  # the kick decays
    # the BDF3 restarts in parts of its first step (backward Euler on an eighth of it):
    # a kick more than ten times smaller (3.8e-5 against 6.7e-4 L one frame on)
    bdf3 = {"order": 3}
    path3 = tmp_path / "earlier3.nc"
    run(SimulationConfig(driving=DRIVE, time={"beat_cycles": 2, **bdf3},
                         output={"per_beat": 20}), path3)
    full3 = simulate(SimulationConfig(driving=DRIVE, time={"beat_cycles": 3, **bdf3},
                                      output={"per_beat": 20}))
    cont3 = simulate(config(path3, perturbation=0.0, time=bdf3))
    diff3 = np.abs(full3.position.values[40:] - cont3.position.values).max(axis=(1, 2))
    assert diff3[0] < 1e-12 and diff3[-1] < 2e-4
    assert diff3[1] < diff[1] / 10


def test_perturbation_tilts_each_segment_in_its_own_frame(earlier):
    path, _, quat = earlier
    p = 1e-3
    state = initial_state(config(path, perturbation=p, seed=3))
    dot = np.abs(np.einsum("ni,ni->n", state.quaternions, quat[-1]))
    angle = 2 * np.arccos(np.clip(dot, 0.0, 1.0))
    assert (angle > 0).all() and angle.max() <= math.sqrt(2) * p * 1.0001
    # the same seed on the straight rod tilts by the same angles
    straight = initial_state(SimulationConfig(initial={"perturbation": p, "seed": 3}))
    angle0 = 2 * np.arccos(np.clip(np.abs(straight.quaternions[:, 0]), 0.0, 1.0))
    np.testing.assert_allclose(angle, angle0, rtol=1e-6, atol=1e-12)


def test_start_from_round_trips_through_toml(earlier):
    path, _, _ = earlier
    cfg = config(path, start_frame=-2)
    again = config_from_toml(cfg.to_toml())
    assert again == cfg and again.initial.start_from == str(path)


@pytest.mark.parametrize(
    ("initial", "message"),
    [
        ({"start_from": 3}, "[initial] start_from = 3 must be the path of a run file"),
        ({"start_from": ""}, "must be the path of a run file"),
        ({"start_frame": 2}, "[initial] start_frame needs [initial] start_from"),
        ({"start_from": "x.nc", "start_frame": 1.5}, "[initial] start_frame"),
    ],
)
def test_bad_start_settings_are_refused_when_loading(initial, message):
    with pytest.raises(ConfigError) as err:
        SimulationConfig(initial=initial)
    assert message in str(err.value)


def test_unusable_files_and_frames_are_refused(earlier, tmp_path):
    path, pos, _ = earlier
    with pytest.raises(ConfigError, match="no such file"):
        initial_state(config(tmp_path / "missing.nc"))
    with pytest.raises(ConfigError, match="out of range: .* has 41 frames"):
        initial_state(config(path, start_frame=41))
    other = tmp_path / "other.h5"
    with h5py.File(other, "w") as f:
        f["time"] = np.arange(3.0)
    with pytest.raises(ConfigError, match="not a run file"):
        initial_state(config(other))
    with pytest.raises(ConfigError, match="has 50 segments; \\[filament\\] segments is 20"):
        initial_state(SimulationConfig(filament={"segments": 20},
                                       initial={"start_from": str(path)}))
    text = tmp_path / "text.nc"
    text.write_text("not HDF5")
    with pytest.raises(ConfigError, match="cannot be read as a run file"):
        initial_state(config(text))
    # a free-space frame lies on z = 0: below 2a from a wall
    with pytest.raises(ConfigError, match="below 2a"):
        initial_state(SimulationConfig(fluid={"wall_height": 0.5},
                                       initial={"start_from": str(path)}))


def test_cli_refuses_a_missing_start_file_in_one_line(tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text('[initial]\nstart_from = "nowhere.nc"\n[time]\nbeat_cycles = 1\n')
    out = tmp_path / "c.nc"
    proc = subprocess.run([sys.executable, "-m", "flagellum.cli", "simulate", str(cfg), "-o",
                           str(out), "-q"], capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 2
    assert "[initial] start_from" in proc.stderr and "no such file" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert not out.exists()
