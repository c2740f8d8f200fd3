"""The periodic stop (``[time] periodic_beats``): a run ends once its beat repeats itself
and is a stable planar or a settled three-dimensional beat; never while a perturbation
grows, hovers, or the beat still changes.

The monitor is checked on synthetic frames whose answer is known (a travelling wave in a
rod that swims and turns as a rigid body, with an out-of-plane part that decays, grows or
stays), then on short real runs: the stop, its message, the CLI's exit code, resuming a
run that the stop would end, and the configuration checks.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from typer.testing import CliRunner

from flagellum.cli import app
from flagellum.config import ConfigError, config_from_dict
from flagellum.rotations import matrix_to_quaternion
from flagellum.simulation import run
from flagellum.stops import (
    PERIODIC_DECAY,
    PERIODIC_FLOOR,
    PERIODIC_THREE_D_MIN,
    PeriodicMonitor,
    stop_reason,
)

PERIOD, PER_BEAT, N, L = 0.5, 10, 12, 1.0


def _rotation(t: float) -> np.ndarray:
    """A rigid rotation turning 0.3 turns a beat about an oblique axis."""
    axis = np.array([1.0, 2.0, 2.0]) / 3.0
    angle = 2.0 * math.pi * 0.3 * t / PERIOD
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k


def feed(monitor: PeriodicMonitor, beats: int, out_of_plane, in_plane=lambda beat: 0.2,
         two_beat: float = 0.0) -> str | None:
    """Feed ``beats`` beats of a wave moving rigidly; return the first stop message.

    ``out_of_plane(beat)`` and ``in_plane(beat)`` are the amplitudes (L) during a beat;
    ``two_beat`` adds a part that alternates from beat to beat (a period of two beats).
    """
    s = np.linspace(0.0, L, N)
    for frame in range(beats * PER_BEAT + 1):
        t = frame * PERIOD / PER_BEAT
        beat = max(frame - 1, 0) // PER_BEAT
        phase = 2.0 * math.pi * t / PERIOD
        y = (in_plane(beat) + two_beat * (-1) ** beat) * s * np.sin(4 * s - phase)
        z = out_of_plane(beat) * s * np.sin(3 * s - phase)
        body = np.stack([s, y, z], axis=1)
        body -= body[0]
        r = _rotation(t)
        positions = body @ r.T + np.array([0.1, -0.2, 0.3]) * t
        quaternions = np.tile(matrix_to_quaternion(r), (N, 1))
        monitor.add(t, positions, quaternions)
        message = monitor.periodic(t)
        if message is not None:
            return message
    return None


def monitor(beats: int = 5, tolerance: float = 1e-5) -> PeriodicMonitor:
    return PeriodicMonitor(beats, tolerance, PERIOD, PER_BEAT, L)


def test_a_rigid_motion_does_not_change_the_shape() -> None:
    """Swimming and turning as a rigid body leave the shape in the first segment's frame
    periodic: a settled 3D beat stops after ``beats`` compared beats, differences at
    round-off."""
    m = monitor()
    message = feed(m, 30, out_of_plane=lambda beat: 0.02)
    assert message is not None and "three-dimensional" in message
    assert m.kind == "three-dimensional"
    assert max(m.differences) < 1e-13
    # the first beat has nothing to compare with, then beats + 1 compared beats
    assert len(m.differences) == m.beats + 1


def test_a_decaying_out_of_plane_part_stops_as_planar() -> None:
    m = monitor()
    message = feed(m, 40, out_of_plane=lambda beat: 1e-4 * math.exp(-0.3 * beat))
    assert message is not None and "planar" in message and m.kind == "planar"
    assert stop_reason(message) == "periodic"
    assert len(m.differences) == m.beats + 1  # as soon as it can tell


@pytest.mark.parametrize("rate", [+0.05, 0.0, -0.5 * PERIODIC_DECAY])
def test_a_growing_or_hovering_or_slowly_decaying_part_runs_on(rate: float) -> None:
    """A small perturbation that grows (an unstable planar beat), stays, or decays more
    slowly than PERIODIC_DECAY repeats itself to far below the tolerance, but must not
    stop the run."""
    m = monitor()
    assert feed(m, 60, out_of_plane=lambda beat: 1e-5 * math.exp(rate * beat)) is None


def test_a_perturbation_decayed_into_the_noise_stops_as_planar() -> None:
    """The extent decays into the noise before the in-plane shape has converged (as at
    fast decay rates in the thesis's map): the stop still recognises a stable planar beat."""
    noise = np.random.default_rng(0).uniform(0.3, 1.0, 100) * 0.5 * PERIODIC_FLOOR
    m = monitor()
    message = feed(m, 60, out_of_plane=lambda beat: max(1e-4 * math.exp(-1.5 * beat),
                                                        noise[beat]),
                   in_plane=lambda beat: 0.2 + 0.01 * 0.6**beat)
    assert message is not None and "noise" in message and m.kind == "planar"


def test_a_perturbation_gone_within_the_first_beat_stops_as_planar() -> None:
    """At low S (S = 2–4, k = 2π in the thesis's map) the seeded tilt is gone within the
    first beat and the extent stays in the solver's noise, without a trend: stable."""
    noise = np.random.default_rng(2).uniform(0.3, 1.0, 100) * 0.01 * PERIODIC_FLOOR
    m = monitor()
    message = feed(m, 30, out_of_plane=lambda beat: 1e-4 * (beat == 0) + noise[beat])
    assert message is not None and "noise" in message
    assert len(m.differences) == m.beats + 1


@pytest.mark.parametrize("seed", range(5))
def test_growth_within_the_noise_runs_on(seed: int) -> None:
    """A mode growing at 0.15 a beat from far below the noise (it would be non-planar
    within 150 beats) is seen growing and does not stop the run, whatever the noise."""
    noise = np.random.default_rng(seed).uniform(0.5, 1.0, 100)
    m = monitor(beats=10)
    assert feed(m, 60, out_of_plane=lambda beat: 1e-14 * math.exp(0.15 * beat)
                * noise[beat]) is None
    assert max(m.extents) < PERIODIC_FLOOR  # it stayed in the noise all along


def test_a_three_dimensional_beat_below_its_minimum_runs_on() -> None:
    """A steady out-of-plane part between the planar and the 3D limits: no verdict."""
    assert feed(monitor(), 40, out_of_plane=lambda beat: 0.3 * PERIODIC_THREE_D_MIN) is None


def test_a_beat_repeating_every_two_beats_runs_on() -> None:
    assert feed(monitor(), 40, out_of_plane=lambda beat: 0.02, two_beat=0.01) is None


def test_a_shape_still_converging_stops_only_within_the_tolerance() -> None:
    """The in-plane amplitude converges by 0.7 a beat: the stop waits until two successive
    beats differ by less than the tolerance (the differences are its own measure)."""
    m = monitor(tolerance=1e-5)
    message = feed(m, 80, out_of_plane=lambda beat: 0.02,
                   in_plane=lambda beat: 0.2 + 0.01 * 0.7**beat)
    assert message is not None
    assert max(m.differences[-m.beats:]) <= 1e-5 < max(m.differences[:-m.beats])


def _config(**time) -> dict:
    return {"filament": {"segments": 50},
            "driving": {"S": [0.0, 0.0, 9.0], "A": [0.0, 0.0, 15.0],
                        "k": [0.0, 0.0, 4 * math.pi]},
            "time": {"beat_cycles": 60, **time},
            "initial": {"perturbation": 1e-4},
            "output": {"per_beat": 10}}


def test_a_stable_planar_run_stops_early_and_resumes_to_the_same_stop(tmp_path) -> None:
    """S = 9, A = 15, k = 4π at N = 50 (planar, stable; its extent falls at 0.2 a beat)
    stops long before its 60 beats (after about 20); a run cut at 8 beats and resumed stops
    at the same frame with the same frames."""
    cfg = config_from_dict(_config(periodic_beats=5))
    whole = run(cfg, tmp_path / "whole.nc")
    assert stop_reason(whole.status) == "periodic" and "planar" in whole.status
    assert whole.frames < 60 * 10 + 1
    short = config_from_dict(_config(periodic_beats=5, beat_cycles=8))
    assert run(short, tmp_path / "cut.nc").status == "completed"
    resumed = run(cfg, tmp_path / "cut.nc", resume=True)
    assert resumed.status == whole.status and resumed.frames == whole.frames
    import xarray as xr

    with xr.open_dataset(tmp_path / "whole.nc") as a, xr.open_dataset(tmp_path / "cut.nc") as b:
        np.testing.assert_array_equal(a.position.values, b.position.values)


def test_the_cli_takes_a_periodic_stop_as_done(tmp_path) -> None:
    (tmp_path / "c.toml").write_text(
        '[filament]\nsegments = 50\n[driving]\nS = [0.0, 0.0, 9.0]\n'
        'A = [0.0, 0.0, 15.0]\nk = [0.0, 0.0, 12.566370614359172]\n'
        '[time]\nbeat_cycles = 60\nperiodic_beats = 5\n[initial]\nperturbation = 1e-4\n'
        '[output]\nper_beat = 10\n')
    result = CliRunner().invoke(app, ["simulate", str(tmp_path / "c.toml"), "-o",
                                      str(tmp_path / "r.nc"), "-q"])
    assert result.exit_code == 0, result.output
    assert "stopped: periodic" in result.output


@pytest.mark.parametrize(("time", "output", "needle"), [
    ({"periodic_tolerance": 1e-5}, {"per_beat": 10}, "needs [time] periodic_beats"),
    ({"periodic_beats": 5}, {"every": 2}, "needs [output] per_beat"),
    ({"periodic_beats": 1}, {"per_beat": 10}, "periodic_beats"),
])
def test_bad_periodic_settings_are_refused(time, output, needle) -> None:
    raw = _config(**time)
    raw["output"] = output
    with pytest.raises(ConfigError, match=needle.replace("[", r"\[").replace("]", r"\]")):
        config_from_dict(raw)


def test_an_undriven_run_cannot_stop_periodic() -> None:
    raw = _config(periodic_beats=5)
    raw["driving"] = {"S": [0.0, 0.0, 0.0]}
    raw["time"] = {"steps": 10, "periodic_beats": 5}
    raw["output"] = {"every": 1}
    with pytest.raises(ConfigError, match="periodic_beats"):
        config_from_dict(raw)
