"""The settle stop's threshold, on synthetic frames whose beat averages are known exactly.

A swimmer near a wall is stopped as settled when the beat-averaged height of its centroid
has stayed within ``[time] settle_tolerance`` (filament lengths) over the last
``settle_beats`` complete beats (:class:`flagellum.stops.SettleMonitor`). The runs of the
other tests use tolerances that either always or never settle, so a wrong factor in the
threshold went unnoticed (issue 31). Here the frames are made by hand:

* within a beat the height oscillates with an amplitude far above the tolerance, at
  frames evenly spaced over the beat, so its beat average is exactly the chosen mean (the
  stop must watch the *beat-averaged* height, not frame-to-frame motion);
* the beat means differ by a chosen fraction of the tolerance: 0.9 settles, 1.1 and 2 do
  not, so a factor of 2 or 10 on the tolerance in either direction fails a test;
* the stop fires on the first frame of the beat after ``beats`` complete beats, not before.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from flagellum import SimulationConfig
from flagellum.problem import assemble
from flagellum.stops import SettleMonitor, stop_reason

PERIOD = 0.25  # beat period (time)
LENGTH = 2.0  # filament length L (length), not 1, so that L-relative and absolute differ
TOLERANCE = 1e-3 * LENGTH  # allowed spread of the beat averages (length)
FRAMES = 16  # saved frames a beat
SEGMENTS = 5
WIGGLE = 50.0 * TOLERANCE  # within-beat oscillation of the height: far above the tolerance


def frame(time: float, mean: float) -> np.ndarray:
    """Segment centres (SEGMENTS, 3) whose centroid height is ``mean`` plus a beat-periodic
    oscillation of amplitude WIGGLE (zero average over FRAMES evenly spaced frames of a beat);
    the heights also vary along the filament, about that centroid."""
    pos = np.zeros((SEGMENTS, 3))
    pos[:, 0] = np.linspace(0.0, LENGTH, SEGMENTS)
    pos[:, 2] = (mean + WIGGLE * math.sin(2 * math.pi * time / PERIOD)
                 + 0.1 * LENGTH * np.linspace(-1.0, 1.0, SEGMENTS))
    return pos


def feed(monitor: SettleMonitor, means: list[float]) -> list[str | None]:
    """Feed FRAMES frames of each beat ``b`` with beat-averaged height ``means[b]``, then the
    first frame of the next beat; ``settled`` after every frame (as the run loop asks)."""
    answers = []
    for beat, mean in enumerate(means):
        for i in range(FRAMES):
            t = (beat + i / FRAMES) * PERIOD
            monitor.add(t, frame(t, mean))
            answers.append(monitor.settled(t))
    t = len(means) * PERIOD
    monitor.add(t, frame(t, means[-1]))
    answers.append(monitor.settled(t))
    return answers


def means_with_spread(fraction: float, beats: int = 3, height: float = 0.3) -> list[float]:
    """Beat means around ``height`` whose max − min is ``fraction`` × TOLERANCE, the extremes
    in the middle of the window (a later beat back inside the range)."""
    spread = fraction * TOLERANCE
    offsets = np.linspace(0.0, spread, beats)
    offsets[[0, 1]] = offsets[[1, 0]]  # not monotone: the check is on max − min
    return [height + float(o) for o in offsets]


def monitor(beats: int = 3) -> SettleMonitor:
    return SettleMonitor(beats, TOLERANCE, PERIOD, LENGTH)


def test_synthetic_frames_have_the_intended_beat_averages() -> None:
    """The construction itself: the within-beat oscillation averages out to rounding over a
    beat, while each frame moves the centroid by up to 50 tolerances."""
    times = np.arange(FRAMES) * PERIOD / FRAMES
    heights = [float(np.mean(frame(t, 0.3)[:, 2])) for t in times]
    assert np.mean(heights) == pytest.approx(0.3, abs=1e-6 * TOLERANCE)
    assert max(heights) - min(heights) > 90 * TOLERANCE


@pytest.mark.parametrize("fraction", [0.0, 0.5, 0.9])
def test_spread_below_the_tolerance_settles(fraction: float) -> None:
    """Beat averages within 0.9 tolerance of each other over 3 beats: settled (a tolerance 2×
    or 10× smaller would not settle at 0.9)."""
    answers = feed(monitor(), means_with_spread(fraction))
    message = answers[-1]
    assert message is not None, "the settle stop did not fire below its tolerance"
    assert stop_reason(message) == "settled"
    assert f"within {fraction * TOLERANCE / LENGTH:.3g} L" in message
    assert f"(tolerance {TOLERANCE / LENGTH:.3g} L)" in message
    assert "over the last 3 beats" in message


@pytest.mark.parametrize("fraction", [1.1, 2.0, 9.0])
def test_spread_above_the_tolerance_does_not_settle(fraction: float) -> None:
    """Beat averages 1.1, 2 and 9 tolerances apart: not settled (a tolerance 2× or 10× larger
    would settle)."""
    answers = feed(monitor(), means_with_spread(fraction))
    assert answers == [None] * len(answers)


@pytest.mark.parametrize("beats", [2, 3, 5])
def test_settles_after_exactly_the_given_number_of_complete_beats(beats: int) -> None:
    """A perfectly steady height: not settled during the first ``beats`` beats (a beat counts
    once it is complete, i.e. when the first frame of the next beat arrives), settled on the
    first frame after them."""
    answers = feed(monitor(beats), [0.3] * beats)
    assert answers[:-1] == [None] * (beats * FRAMES)
    assert answers[-1] is not None and f"over the last {beats} beats" in answers[-1]


def test_only_the_last_beats_count() -> None:
    """An early beat far from the rest (the swimmer still approaching) does not keep the stop
    from firing once the last ``beats`` averages agree; a late jump does."""
    approach = [0.3 + 20 * TOLERANCE] + means_with_spread(0.9)
    answers = feed(monitor(), approach)
    assert answers[-1] is not None
    assert answers[:-FRAMES - 1] == [None] * (len(answers) - FRAMES - 1)
    late = means_with_spread(0.9) + [0.3 + 20 * TOLERANCE]
    late_answers = feed(monitor(), late)
    assert late_answers[3 * FRAMES] is not None  # settled once, after the first three beats
    assert late_answers[-1] is None  # the jump enters the window


def test_config_tolerance_is_in_filament_lengths() -> None:
    """``[time] settle_tolerance`` is in filament lengths: the monitor of a run with
    L = 2 allows 2 × settle_tolerance (length), over ``settle_beats`` beats of its period."""
    cfg = SimulationConfig(
        filament={"segments": 10, "spacing": 0.2, "radius": 0.01},
        fluid={"model": "rft", "wall_height": 1.0},
        driving={"S": [0, 0, 9.0], "A": [0, 0, 10.0], "k": [0, 0, 2 * math.pi]},
        time={"settle_beats": 4, "settle_tolerance": 3e-3},
    )
    mon = assemble(cfg).settle_monitor()
    assert mon is not None
    assert cfg.length == pytest.approx(2.0)
    assert mon.tolerance == pytest.approx(3e-3 * 2.0, rel=1e-12)
    assert mon.beats == 4
    assert mon.period == pytest.approx(cfg.beat_period, rel=1e-12)
