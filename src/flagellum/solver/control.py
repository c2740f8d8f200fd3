"""Step-size control: which time each step ends at, which states are saved, when to stop.

Two controllers share one small interface (``next_time``, ``accept``, ``saves``,
``finished``, ``fraction``, ``state``/``restore``), so the time loop never asks
which one it has:

* :class:`FixedSteps`: a uniform grid. Without ``per_beat`` step ``k`` ends at
  exactly ``k · h`` and every ``every``-th state is saved; with ``per_beat = P``
  the frames are at exactly ``j T / P`` and each frame interval is split into the
  fewest equal steps no larger than the requested step.
* :class:`AdaptiveSteps`: steps chosen by a local error estimate. The BDF2
  corrector is compared with the quadratic extrapolation (predictor) of the last
  three states (Milne's device): the local truncation error is ``C (y_c − y_p)``
  with the variable-step constant ``C`` of :func:`bdf2_error_constant` (``2/11``
  at equal steps only). A step whose estimated error of any segment position
  exceeds ``error_tolerance · L`` is rejected and retried shorter; the next step
  is scaled by ``0.9 (1/E)^{1/3}`` within ``[0.2, 2]`` (2 keeps the
  variable-step BDF2 zero-stable), and shrunk when Broyden needed many
  iterations. Steps never cross a frame time, so frames are at exactly
  ``j T / P``, and never go below the reference step ``μΔL⁴/K_B`` (accepted there
  whatever the estimate, so a run cannot stall). The first two steps have no
  estimate (the predictor needs three states), so they are taken at that floor
  (at most the configured first step) and the step then grows at most 2× a step:
  an uncontrolled first step of T/50 had set an error floor of about 7e-4 L
  whatever the tolerance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flagellum.solver.stepper import StepReport
from flagellum.state import RodState

#: Milne constant of BDF2 with a quadratic predictor, equal steps only (h = h' = h'').
MILNE_BDF2 = 2.0 / 11.0


def bdf2_error_constant(step: float, last_dt: float, previous_dt: float) -> float:
    """Milne constant ``C`` of the variable-step BDF2 with a quadratic predictor.

    The step ``h`` follows the steps ``h'`` and ``h''`` (newest first). The
    corrector (variable-step BDF2, step ratio ``ρ = h/h'``) has the local error
    ``y_c − y(t+h) ≈ c h³ y⁽³⁾`` with ``c = (1+ρ)²/(6ρ(1+2ρ))``; the quadratic
    extrapolation of the last three states has ``y(t+h) − y_p ≈ P h³ y⁽³⁾`` with
    ``P = (h+h')(h+h'+h'')/(6h²)``. So ``y_c − y_p ≈ (c + P) h³ y⁽³⁾`` and

        LTE = y_c − y(t+h) ≈ C (y_c − y_p),   C = c / (c + P).

    ``C = 2/11`` at equal steps; that equal-step value reads 0.79 of the true
    error right after the step doubles and 2.5 times it at a ratio of 0.2.

    Parameters
    ----------
    step, last_dt, previous_dt : float
        ``h``, ``h'``, ``h''`` (time), all positive.

    Returns
    -------
    float
        ``C`` (dimensionless), between 0 and 1.
    """
    h, h1, h2 = float(step), float(last_dt), float(previous_dt)
    rho = h / h1
    c = (1.0 + rho) ** 2 / (6.0 * rho * (1.0 + 2.0 * rho))
    p = (h + h1) * (h + h1 + h2) / (6.0 * h * h)
    return c / (c + p)


@dataclass(frozen=True)
class FixedSteps:
    """Uniform step grid with exact frame times.

    Attributes
    ----------
    dt : float
        Step size (time).
    steps_per_frame : int
        Steps between saved frames.
    total_steps : int
        Steps of the whole run.
    frame_interval : float | None
        Exact time between frames for ``per_beat`` output (else None: times are ``k · dt``).
    """

    dt: float
    steps_per_frame: int
    total_steps: int
    frame_interval: float | None = None

    @classmethod
    def from_config(cls, cfg) -> FixedSteps:
        """The grid a :class:`~flagellum.config.SimulationConfig` asks for."""
        dt = cfg.dt
        per_beat = cfg.output.per_beat
        if per_beat is None:
            return cls(dt=dt, steps_per_frame=int(cfg.output.every),
                       total_steps=int(cfg.total_steps))
        interval = cfg.beat_period / per_beat
        sub = max(1, math.ceil(interval / dt * (1.0 - 1e-12)))
        if cfg.time.steps is not None:
            frames = int(math.floor(cfg.time.steps * dt / interval + 1e-9))
        else:
            frames = int(round(cfg.end_time / interval))
        return cls(dt=interval / sub, steps_per_frame=sub, total_steps=max(frames, 1) * sub,
                   frame_interval=interval)

    def time(self, k: int) -> float:
        """Exact time at the end of step ``k`` (``k = 0`` is the start)."""
        if self.frame_interval is None:
            return k * self.dt
        j, r = divmod(k, self.steps_per_frame)
        return j * self.frame_interval + r * (self.frame_interval / self.steps_per_frame)

    @property
    def frames(self) -> int:
        """Number of frames, the initial one included."""
        return self.total_steps // self.steps_per_frame + 1

    # -- controller interface -------------------------------------------------
    def next_time(self, state: RodState) -> float:
        """End time of the next step."""
        return self.time(state.step + 1)

    def accept(self, before: RodState, after: RodState, report: StepReport) -> bool:
        """Fixed steps are always accepted."""
        return True

    def saves(self, state: RodState) -> bool:
        """Whether ``state`` is a frame."""
        return state.step % self.steps_per_frame == 0

    def finished(self, state: RodState) -> bool:
        """Whether the run has reached its end."""
        return state.step >= self.total_steps

    def fraction(self, state: RodState) -> float:
        """Fraction of the run done."""
        return state.step / self.total_steps

    def state(self) -> dict[str, float]:
        """Controller state for checkpoints (none: the grid is fixed)."""
        return {}

    def restore(self, values: dict[str, float]) -> None:
        """Restore :meth:`state` (nothing to do)."""


class AdaptiveSteps:
    """Local-error-controlled steps with frames at exact times.

    Parameters
    ----------
    first_dt : float
        Size of the first step (time).
    frame_interval : float
        Time between frames (time).
    end_time : float
        End of the run (time).
    tolerance : float
        Allowed local error of any segment position (length).
    min_dt : float
        Smallest step (time) the controller takes; a step at this size is accepted
        whatever its error estimate (and counted in ``floor_steps``), so a run can
        never stall. Default: no floor.
    max_iterations_hint : int
        Broyden iterations above which the next step is shortened.
    """

    def __init__(self, first_dt: float, frame_interval: float, end_time: float,
                 tolerance: float, min_dt: float = 0.0,
                 max_iterations_hint: int = 12) -> None:
        self.min_dt = min(min_dt, frame_interval)
        self.floor_steps = 0
        self.dt = max(min(first_dt, frame_interval), self.min_dt)
        self.frame_interval = frame_interval
        self.frames_total = max(1, int(round(end_time / frame_interval)))
        self.tolerance = tolerance
        self.max_iterations_hint = max_iterations_hint
        self.frame = 0  # index of the last frame reached
        self.rejected = 0
        self.last_error = float("nan")
        self._just_rejected = False

    @classmethod
    def from_config(cls, cfg) -> AdaptiveSteps:
        """The controller of an adaptive :class:`~flagellum.config.SimulationConfig`."""
        interval = cfg.beat_period / cfg.output.per_beat
        return cls(first_dt=cfg.dt, frame_interval=interval, end_time=cfg.end_time,
                   tolerance=cfg.time.error_tolerance * cfg.length,
                   min_dt=cfg.reference_dt)

    def _frame_time(self, j: int) -> float:
        return j * self.frame_interval

    def next_time(self, state: RodState) -> float:
        """End time of the next step: ``t + h``, never past the next frame time.

        A step with no error estimate (the first two of a run) is at most the floor
        ``min_dt`` (when there is one).
        """
        step = self.dt
        if state.previous_dt <= 0.0 and self.min_dt > 0.0:
            step = min(step, self.min_dt)
        target = self._frame_time(self.frame + 1)
        remaining = target - state.time
        stretch = 1.0 if self._just_rejected else 1.2  # never stretch a step just shortened
        if remaining <= stretch * step:
            return target
        if remaining < 2.0 * step:
            return state.time + 0.5 * remaining  # two equal steps instead of a tiny one
        return state.time + step

    def error(self, before: RodState, after: RodState) -> float:
        """Estimated local error (length) of the step ``before → after``, or NaN."""
        if before.last_dt <= 0.0 or before.previous_dt <= 0.0:
            return float("nan")
        h = after.time - before.time
        t0 = 0.0
        t1 = -before.last_dt
        t2 = t1 - before.previous_dt
        x = h
        l0 = (x - t1) * (x - t2) / ((t0 - t1) * (t0 - t2))
        l1 = (x - t0) * (x - t2) / ((t1 - t0) * (t1 - t2))
        l2 = (x - t0) * (x - t1) / ((t2 - t0) * (t2 - t1))
        predicted = (l0 * before.positions + l1 * before.previous_positions
                     + l2 * before.earlier_positions)
        constant = bdf2_error_constant(h, before.last_dt, before.previous_dt)
        return constant * float(np.max(np.abs(after.positions - predicted)))

    def accept(self, before: RodState, after: RodState, report: StepReport) -> bool:
        """Accept or reject a step, and choose the next step size."""
        h = after.time - before.time
        err = self.error(before, after)
        self.last_error = err
        if math.isnan(err):
            factor = 1.0
        else:
            ratio = err / self.tolerance
            factor = 2.0 if ratio == 0.0 else min(2.0, max(0.2, 0.9 * ratio ** (-1.0 / 3.0)))
            if ratio > 1.0 and h > self.min_dt * (1.0 + 1e-9):
                self.rejected += 1
                self.dt = max(h * factor, self.min_dt)
                self._just_rejected = True
                return False
            if ratio > 1.0:
                self.floor_steps += 1
        self._just_rejected = False
        if report.iterations > self.max_iterations_hint or report.retries:
            factor = min(factor, 0.7)
        self.dt = min(max(h * factor, self.min_dt), self.frame_interval)
        if math.isclose(after.time, self._frame_time(self.frame + 1), rel_tol=0, abs_tol=0):
            self.frame += 1
        return True

    def saves(self, state: RodState) -> bool:
        """Whether ``state`` is a frame (the controller lands exactly on frame times)."""
        return state.time == self._frame_time(self.frame) and state.step > 0

    def finished(self, state: RodState) -> bool:
        """Whether the last frame has been reached."""
        return self.frame >= self.frames_total

    def fraction(self, state: RodState) -> float:
        """Fraction of the run done."""
        return min(1.0, state.time / (self.frames_total * self.frame_interval))

    def state(self) -> dict[str, float]:
        """Controller state for checkpoints."""
        return {"step": self.dt, "frame": self.frame, "rejected": self.rejected,
                "just_rejected": int(self._just_rejected), "floor_steps": self.floor_steps}

    def restore(self, values: dict[str, float]) -> None:
        """Restore :meth:`state`."""
        self.dt = float(values["step"])
        self.frame = int(values["frame"])
        self.rejected = int(values["rejected"])
        self._just_rejected = bool(int(values["just_rejected"]))
        self.floor_steps = int(values["floor_steps"])


def make_control(cfg):
    """The step controller of a configuration."""
    if cfg.time.adaptive:
        return AdaptiveSteps.from_config(cfg)
    return FixedSteps.from_config(cfg)
