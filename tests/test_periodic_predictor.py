"""The guess from one beat earlier (:mod:`flagellum.solver.predictor`): exact where the
solution repeats, never where it cannot, carried through checkpoints, and what it buys."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flagellum import run
from flagellum.config import SimulationConfig, config_from_dict
from flagellum.simulation import build_stepper, initial_state
from flagellum.solver.control import FixedSteps
from flagellum.solver.predictor import PeriodicPredictor, steps_per_period
from flagellum.store import open_run

BLOCKS = (slice(0, 2), slice(2, 5))


def _beat(m: int, period: int) -> np.ndarray:
    """A solution that repeats every ``period`` steps on top of a steady drift, (5,)."""
    phase = 2.0 * math.pi * m / period
    periodic = np.array([0.0, 0.0, math.sin(phase), math.cos(3 * phase), math.sin(5 * phase)])
    return periodic + 1e-3 * m * np.array([1.0, -2.0, 0.0, 0.0, 0.0])


def _feed(predictor: PeriodicPredictor, period: int, steps: int, step: float,
          bad: float = 0.1) -> list[np.ndarray]:
    """Run ``steps`` steps through ``predictor`` with a polynomial guess ``bad`` off."""
    guesses = []
    for m in range(steps):
        start, solution = _beat(m, period), _beat(m + 1, period)
        guesses.append(predictor.guess(start, step, solution + bad))
        predictor.record(start, solution, step)
    return guesses


def test_steps_per_period_is_a_whole_number_or_none():
    assert steps_per_period(1.0, 0.025) == 40
    assert steps_per_period(2 * math.pi, 2 * math.pi / 40) == 40
    assert steps_per_period(1.0, 1.0 / 40.5) is None  # not a whole number of steps
    assert steps_per_period(1.0, 0.5) is None  # too few steps a beat
    assert steps_per_period(None, 0.1) is None  # undriven
    assert steps_per_period(1.0, 0.0) is None


def test_the_periodic_guess_is_exact_on_a_drifting_periodic_solution():
    """After ``P + 3`` steps the guess is the next solution (periodic part and steady
    drift), chosen over a worse polynomial one, block by block."""
    period, step = 8, 0.125
    predictor = PeriodicPredictor(1.0, BLOCKS)
    guesses = _feed(predictor, period, 3 * period, step)
    # the first P + 2 guesses have too short a history, the next one no record of which
    # guess was closer: the polynomial one
    for m in range(period + 3):
        np.testing.assert_array_equal(guesses[m], _beat(m + 1, period) + 0.1)
    for m in range(period + 3, 3 * period):
        np.testing.assert_allclose(guesses[m], _beat(m + 1, period), atol=1e-12)
    assert predictor.periodic


def test_a_better_polynomial_guess_is_kept():
    """Where the polynomial guess was closer on the last step, it stays the guess."""
    period, step = 8, 0.125
    predictor = PeriodicPredictor(1.0, BLOCKS)
    guesses = _feed(predictor, period, 3 * period, step, bad=0.0)
    for m in range(3 * period):
        np.testing.assert_array_equal(guesses[m], _beat(m + 1, period))
    assert not predictor.periodic


def test_no_periodic_guess_when_the_state_or_the_step_does_not_continue_the_history():
    period, step = 8, 0.125
    predictor = PeriodicPredictor(1.0, BLOCKS)
    _feed(predictor, period, 3 * period, step)
    m = 3 * period
    # another state than the newest entry (bit for bit): the history starts again
    other = _beat(m, period) + 1e-15
    polynomial = _beat(m + 1, period) + 0.1
    np.testing.assert_array_equal(predictor.guess(other, step, polynomial), polynomial)
    assert not predictor.periodic
    # a halved step from the right state: likewise
    predictor = PeriodicPredictor(1.0, BLOCKS)
    _feed(predictor, period, 3 * period, step)
    np.testing.assert_array_equal(predictor.guess(_beat(m, period), step / 2, polynomial),
                                  polynomial)
    # a step that is not a whole fraction of the period never gets one
    predictor = PeriodicPredictor(1.0, BLOCKS)
    guesses = _feed(predictor, period, 3 * period, 1.0 / 8.5)
    for m, g in enumerate(guesses):
        np.testing.assert_array_equal(g, _beat(m + 1, period) + 0.1)


def test_the_history_survives_arrays_and_restore():
    period, step = 8, 0.125
    a = PeriodicPredictor(1.0, BLOCKS)
    _feed(a, period, 2 * period + 3, step)  # the ring has wrapped round
    b = PeriodicPredictor(1.0, BLOCKS)
    b.restore(a.arrays())
    m = 2 * period + 3
    start, polynomial = _beat(m, period), _beat(m + 1, period) + 0.1
    np.testing.assert_array_equal(b.guess(start, step, polynomial),
                                  a.guess(start, step, polynomial))
    b.restore(None)
    np.testing.assert_array_equal(b.guess(start, step, polynomial), polynomial)
    with pytest.raises(ValueError, match="does not fit"):
        b.restore({**a.arrays(), "capacity": np.array(2)})


def _planar(beats: float, **time) -> SimulationConfig:
    return SimulationConfig(
        filament={"segments": 20, "radius": 0.025, "spacing": 0.05},
        driving={"S": [0, 0, 9.0], "A": [0, 0, 15.0], "k": [0, 0, 4 * math.pi]},
        time={"steps_per_beat": 40, "beat_cycles": beats, **time})


def _iterations_and_state(cfg: SimulationConfig, periodic: bool, beats: int):
    grid = FixedSteps.from_config(cfg)
    stepper = build_stepper(cfg)
    if not periodic:
        stepper.predictor.period = None
    state = initial_state(cfg)
    spb = 40
    for k in range(1, (beats - 1) * spb + 1):
        state, _ = stepper.advance(state, grid.time(k))
    iterations = 0
    for k in range((beats - 1) * spb + 1, beats * spb + 1):
        state, report = stepper.advance(state, grid.time(k))
        iterations += report.iterations
    return iterations, state


def test_a_settled_planar_beat_takes_far_fewer_iterations_to_the_same_steps():
    """On a settled planar beat the periodic guess halves the iterations of a beat, and the
    steps it converges to are those of the polynomial guess to the solver's tolerance."""
    cfg = _planar(6)
    with_periodic, a = _iterations_and_state(cfg, True, 6)
    without, b = _iterations_and_state(cfg, False, 6)
    assert with_periodic < 0.6 * without
    assert np.abs(a.positions - b.positions).max() < 1e-5
    assert np.abs(a.increments - b.increments).max() < 1e-5


def test_resume_after_the_history_filled_continues_to_the_same_numbers(tmp_path):
    """A run stopped once the periodic guess is in use and resumed equals the uninterrupted
    run: the checkpoint carries the history (without it the resumed steps would differ at
    the tolerance, 1e-6)."""
    d = _planar(1).to_dict()
    d["time"] = {"steps_per_beat": 40, "steps": 130}
    d["output"] = {"every": 10}
    whole = run(config_from_dict(d), tmp_path / "whole.nc")
    part = tmp_path / "part.nc"
    run(config_from_dict({**d, "time": {"steps_per_beat": 40, "steps": 100}}), part)
    resumed = run(config_from_dict(d), part, resume=True)
    assert whole.completed and resumed.completed
    a, b = open_run(tmp_path / "whole.nc"), open_run(part)
    np.testing.assert_array_equal(a.time.values, b.time.values)
    assert np.abs(a.position.values - b.position.values).max() < 1e-12
    np.testing.assert_array_equal(a.iterations.values, b.iterations.values)


def test_blocks_must_tile_the_unknowns_in_order():
    with pytest.raises(ValueError, match="consecutive"):
        PeriodicPredictor(1.0, (slice(0, 2), slice(3, 5)))
    with pytest.raises(ValueError, match="consecutive"):
        PeriodicPredictor(1.0, (slice(1, 2), slice(2, 5)))
