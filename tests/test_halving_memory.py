"""The remembered halving depth of :class:`flagellum.solver.stepper.HalvingSteps`: after a
step had to be halved, the next ones start as parts of that size (no attempt bound to fail),
the depth falls back one level after ``HALVING_RELAX_AFTER`` calm steps, and ``--resume``
carries it (the checkpoint's ``halving_depth`` and ``halving_calm``).

A stepper whose attempt fails whenever its step is longer than a limit that depends on
time stands in for the rod where it folds onto itself: the attempts it makes are known.
"""

from __future__ import annotations

from dataclasses import dataclass

import h5netcdf
import numpy as np
import pytest

from flagellum.config import config_from_dict
from flagellum.problem import initial_state
from flagellum.solver import stepper as stepper_module
from flagellum.solver.stepper import HALVING_RELAX_AFTER, HalvingSteps, StepFailure
from flagellum.store.checkpoint import (
    Checkpoint,
    read_checkpoint_group,
    write_checkpoint_group,
)


@dataclass
class _State:
    time: float = 0.0
    step: int = 0


class _Limited(HalvingSteps):
    """Attempts fail when longer than ``limit(time)``; every attempt is logged."""

    max_retries = 6
    last_failure = ""

    def __init__(self, limit, remembers: bool) -> None:
        self.limit = limit
        self.remembers_halvings = remembers
        self.attempts: list[tuple[float, float, bool]] = []

    def _attempt(self, state, step, report):
        ok = step <= self.limit(state.time) * (1 + 1e-12)
        self.attempts.append((state.time, step, ok))
        return _State(state.time + step, state.step) if ok else None


def _run(stepper: _Limited, steps: int, h: float = 1.0) -> list:
    state = _State()
    reports = []
    for i in range(steps):
        state, report = stepper.advance(state, (i + 1) * h)
        reports.append(report)
    return reports


def test_without_memory_every_step_first_tries_the_whole_step() -> None:
    """The published behaviour (and ``remembers_halvings = False``): a step that fails at
    full length fails again at the next step before it is halved."""
    s = _Limited(lambda t: 0.25 if t < 6 else 1.0, remembers=False)
    _run(s, 4)
    failed = [a for a in s.attempts if not a[2]]
    assert len(failed) == 4 * 3  # each step: whole and both halves fail, quarters pass


def test_with_memory_the_next_steps_start_at_the_depth_needed() -> None:
    """Steps that all need quarters: after the first, only quarters are tried, until the
    calm steps make it probe halves again (which fail, and the depth goes back to 2)."""
    s = _Limited(lambda t: 0.25 if t < 100 else 1.0, remembers=True)
    reports = _run(s, 1 + HALVING_RELAX_AFTER)
    failed = [a for a in s.attempts if not a[2]]
    assert len(failed) == 3  # only the first step's failed attempts
    assert [r.depth for r in reports] == [2] * (1 + HALVING_RELAX_AFTER)
    # the first step: 1 and 0.5 fail, two quarters, 0.5 fails, two quarters; then quarters
    assert all(step == pytest.approx(0.25) and ok for _, step, ok in s.attempts[7:])
    s.attempts.clear()
    state, report = s.advance(_State(float(1 + HALVING_RELAX_AFTER)), 2.0 + HALVING_RELAX_AFTER)
    assert report.depth == 2 and sum(not a[2] for a in s.attempts) == 2  # two halves probed
    assert s.halving_state()["depth"] == 2


def test_the_depth_falls_back_one_level_after_calm_steps() -> None:
    """Once the limit is gone, the parts double every HALVING_RELAX_AFTER scheduled steps
    until the steps are whole again; they end exactly at the scheduled times."""
    s = _Limited(lambda t: 0.25 if t < 1 else 1.0, remembers=True)
    reports = _run(s, 1 + 3 * HALVING_RELAX_AFTER)
    depths = [r.depth for r in reports]
    expected = [2] + [2] * HALVING_RELAX_AFTER + [1] * HALVING_RELAX_AFTER \
        + [0] * HALVING_RELAX_AFTER
    assert depths == expected
    ends = np.cumsum([step for _, step, ok in s.attempts if ok])
    assert set(range(1, len(reports) + 1)) <= {round(e, 12) for e in ends}
    assert s.halving_state() == {"depth": 0, "calm": HALVING_RELAX_AFTER}


def test_a_deeper_need_raises_the_depth_and_the_budget_holds() -> None:
    s = _Limited(lambda t: 0.25 if t < 2 else (0.0625 if t < 3 else 1.0), remembers=True)
    reports = _run(s, 4)
    assert [r.depth for r in reports[:3]] == [2, 2, 4]
    s.max_retries = 2  # a limit below the budget: the step still fails as before
    s.restore_halving(None)
    s.limit = lambda t: 0.01
    with pytest.raises(StepFailure):
        s.advance(_State(10.0, 0), 11.0)


def test_the_rod_stepper_remembers_and_the_replica_does_not() -> None:
    from flagellum.solver.reference import ReferenceStepper
    from flagellum.solver.stepper import Stepper

    assert Stepper.remembers_halvings is True
    assert ReferenceStepper.halving_state(object.__new__(ReferenceStepper)) is None
    assert stepper_module.HALVING_RELAX_AFTER >= 1


def test_the_checkpoint_carries_the_depth(tmp_path) -> None:
    cfg = config_from_dict({"filament": {"segments": 6}, "time": {"beat_cycles": 1}})
    state = initial_state(cfg)
    for halving in ({"depth": 3, "calm": 1}, None):
        cp = Checkpoint(state=state, inverse=None, inverse_step=0.0, stale=True, frames=1,
                        control={}, halving=halving)
        path = tmp_path / "cp.nc"
        with h5netcdf.File(path, "w") as f:
            write_checkpoint_group(f, cp)
        with h5netcdf.File(path, "r") as f:
            back = read_checkpoint_group(f.groups["checkpoint"])
        assert back.halving == halving
