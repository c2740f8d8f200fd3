"""The guess from one beat earlier (:mod:`flagellum.solver.predictor`): exact where the
solution repeats, never where it cannot, carried through checkpoints, and what it buys."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flagellum import run
from flagellum.config import SimulationConfig, config_from_dict
from flagellum.problem import build_stepper, initial_state
from flagellum.solver.control import FixedSteps
from flagellum.solver.predictor import PeriodicPredictor, steps_per_period
from flagellum.store import open_run

BLOCKS = (slice(0, 3), slice(3, 9))  # a position, then two 3-vectors
IDENTITY = np.eye(3)


def _pattern(m: int, period: int) -> np.ndarray:
    """A step's solution in the frame of its start that repeats every ``period`` steps: a
    displacement and two vectors, (9,)."""
    phase = 2.0 * math.pi * m / period
    return np.array([1e-3, 2e-3 * math.sin(phase), 0.0,
                     math.sin(phase), math.cos(3 * phase), 0.5,
                     math.sin(5 * phase), 0.2, math.cos(phase)])


def _turn(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _run_of(period: int, steps: int, turn: float = 0.0):
    """Lab-frame states of a solution that repeats in a frame turning by ``turn`` a step
    about z: ``[(start, frame, origin, solution), ...]``."""
    out = []
    position = np.zeros(3)
    start = np.concatenate((position, np.zeros(6)))
    for m in range(steps):
        frame = _turn(turn * m)
        y = _pattern(m + 1, period)
        solution = np.concatenate((position + frame @ y[:3], frame @ y[3:6], frame @ y[6:9]))
        out.append((start, frame, position, solution))
        start, position = solution, solution[:3].copy()
    return out


def _feed(predictor: PeriodicPredictor, run, step: float, bad: float = 0.1):
    """Each step of ``run`` through ``predictor``, with a polynomial guess ``bad`` off."""
    guesses = []
    for start, frame, origin, solution in run:
        guesses.append(predictor.guess(start, step, solution + bad, frame, origin))
        predictor.record(start, solution, step, frame, origin)
    return guesses


def test_steps_per_period_is_a_whole_number_or_none():
    assert steps_per_period(1.0, 0.025) == 40
    assert steps_per_period(2 * math.pi, 2 * math.pi / 40) == 40
    assert steps_per_period(1.0, 1.0 / 40.5) is None  # not a whole number of steps
    assert steps_per_period(1.0, 0.5) is None  # too few steps a beat
    assert steps_per_period(None, 0.1) is None  # undriven
    assert steps_per_period(1.0, 0.0) is None


@pytest.mark.parametrize("turn", [0.0, 0.037])
def test_the_periodic_guess_is_exact_where_the_solution_repeats_in_the_turning_frame(turn):
    """After ``P + 3`` steps the guess is the next solution, chosen over a worse polynomial
    one: on a swimmer that drifts, and on one that also turns steadily (a rolling beat),
    which the lab frame does not see repeat."""
    period, step = 8, 0.125
    run = _run_of(period, 4 * period, turn)
    guesses = _feed(PeriodicPredictor(1.0, BLOCKS), run, step)
    # the first P + 3 steps fill the history, the next has no record of which guess was
    # closer: the polynomial one
    for m in range(period + 4):
        np.testing.assert_array_equal(guesses[m], run[m][3] + 0.1)
    for m in range(period + 4, 4 * period):
        np.testing.assert_allclose(guesses[m], run[m][3], atol=1e-12)
    if turn:  # the same run kept in the lab frame (no frame) is not periodic there
        lab = [(a, IDENTITY, np.zeros(3), d) for a, _, _, d in run]
        guesses = _feed(PeriodicPredictor(1.0, BLOCKS), lab, step, bad=0.01)
        assert max(np.abs(g - r[3]).max() for g, r in zip(guesses, run, strict=True)) > 0.01


def test_a_better_polynomial_guess_is_kept():
    """Where the polynomial guess was closer on the last step, it stays the guess."""
    period, step = 8, 0.125
    predictor = PeriodicPredictor(1.0, BLOCKS)
    run = _run_of(period, 3 * period)
    guesses = _feed(predictor, run, step, bad=0.0)
    for g, (_, _, _, solution) in zip(guesses, run, strict=True):
        np.testing.assert_array_equal(g, solution)
    assert not predictor.periodic


def test_no_periodic_guess_when_the_state_or_the_step_does_not_continue_the_history():
    period, step = 8, 0.125
    run = _run_of(period, 4 * period)
    history, (start, frame, origin, solution) = run[:-1], run[-1]
    polynomial = solution + 0.1
    predictor = PeriodicPredictor(1.0, BLOCKS)
    _feed(predictor, history, step)
    assert predictor.periodic
    # another state than the newest solution (bit for bit): the history starts again
    other = start + 1e-15
    np.testing.assert_array_equal(predictor.guess(other, step, polynomial, frame, origin),
                                  polynomial)
    assert not predictor.periodic
    # a halved step from the right state: likewise
    predictor = PeriodicPredictor(1.0, BLOCKS)
    _feed(predictor, history, step)
    np.testing.assert_array_equal(
        predictor.guess(start, step / 2, polynomial, frame, origin), polynomial)
    # a step that is not a whole fraction of the period never gets one
    predictor = PeriodicPredictor(1.0, BLOCKS)
    for g, r in zip(_feed(predictor, run, 1.0 / 8.5), run, strict=True):
        np.testing.assert_array_equal(g, r[3] + 0.1)


def test_the_history_survives_arrays_and_restore():
    period, step = 8, 0.125
    run = _run_of(period, 2 * period + 5, 0.037)  # the ring has wrapped round
    a = PeriodicPredictor(1.0, BLOCKS)
    _feed(a, run[:-1], step)
    b = PeriodicPredictor(1.0, BLOCKS)
    b.restore(a.arrays())
    start, frame, origin, solution = run[-1]
    polynomial = solution + 0.1
    np.testing.assert_array_equal(b.guess(start, step, polynomial, frame, origin),
                                  a.guess(start, step, polynomial, frame, origin))
    b.restore(None)
    np.testing.assert_array_equal(b.guess(start, step, polynomial, frame, origin), polynomial)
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
        PeriodicPredictor(1.0, (slice(0, 3), slice(4, 9)))
    with pytest.raises(ValueError, match="consecutive"):
        PeriodicPredictor(1.0, (slice(1, 3), slice(3, 9)))


def test_the_checkpoint_group_holds_the_history_by_its_documented_names(tmp_path):
    """``predictor``: ``history``, ``newest``, ``errors``, attributes ``step`` and
    ``capacity`` (docs/trajectory-format.md); a checkpoint without the group reads as an
    empty history."""
    import h5netcdf

    from flagellum.store.checkpoint import (
        Checkpoint,
        read_checkpoint_group,
        write_checkpoint_group,
    )

    cfg = _planar(1)
    grid = FixedSteps.from_config(cfg)
    stepper = build_stepper(cfg)
    state = initial_state(cfg)
    for k in range(1, 50):
        state, _ = stepper.advance(state, grid.time(k))
    arrays = stepper.predictor_state()
    for name, predictor in (("with.nc", arrays), ("without.nc", None)):
        with h5netcdf.File(tmp_path / name, "w") as f:
            write_checkpoint_group(f, Checkpoint(state, None, 0.0, True, 1, {}, 0, predictor))
    with h5netcdf.File(tmp_path / "with.nc", "r") as f:
        group = f["checkpoint"].groups["predictor"]
        assert set(group.variables) == {"history", "newest", "errors"}
        assert int(group.attrs["capacity"]) == 43 and group["history"].shape == (43, 120)
        back = read_checkpoint_group(f["checkpoint"]).predictor
    for key in ("history", "newest", "errors", "step", "capacity"):
        np.testing.assert_array_equal(back[key], arrays[key])
    with h5netcdf.File(tmp_path / "without.nc", "r") as f:
        assert "predictor" not in f["checkpoint"].groups
        assert read_checkpoint_group(f["checkpoint"]).predictor is None


def test_no_history_is_kept_where_the_step_is_not_a_whole_fraction_of_the_period():
    """An explicit step with ``T/h`` not a whole number never gets a periodic guess, so the
    stepper keeps no history for it (and its checkpoint carries none)."""
    cfg = _planar(1).to_dict()
    cfg["time"] = {"dt": 1.0 / (40.5 * 9.0**4), "steps": 60}
    cfg = config_from_dict(cfg)
    assert not build_stepper(cfg).predictor.applies(cfg.dt)
    grid = FixedSteps.from_config(cfg)
    stepper = build_stepper(cfg)
    state = initial_state(cfg)
    for k in range(1, 61):
        state, _ = stepper.advance(state, grid.time(k))
    assert stepper.predictor_state() is None
    assert build_stepper(_planar(1)).predictor.applies(_planar(1).dt)
