"""One implicit step of the rod: guess, approximate Jacobian, Broyden, retries.

The first step is backward Euler, the second the variable-step BDF2, and every later one
the BDF2 or, with ``order = 3``, the variable-step BDF3, whose first scheduled step is
taken in parts (:meth:`Stepper._sub_step_ends`; see :mod:`flagellum.solver.residual`).
A step that Broyden cannot converge in its budget is first retried with a freshly
computed Jacobian, then split into two half steps that end at the same time
(recursively, up to ``max_retries`` halvings); if that fails too, :class:`StepFailure` is
raised and the caller keeps everything saved so far.

The stepper is given its physics as objects: the hydrodynamics (anything with
``mobility``, :class:`flagellum.hydro.Hydrodynamics`), the driving (anything with
``moments(time)``, :class:`flagellum.driving.Driving`) and a list of external forces
(:class:`flagellum.forces.ExternalForce`). For the built-in ones (RPY or RFT, the
steric repulsion) each Broyden solve runs as one compiled kernel
(:mod:`flagellum.solver.compiled`); any other object takes the Python iteration
(:func:`~flagellum.solver.broyden.bad_broyden`), which gives the same iterates.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from flagellum.driving import Driving
from flagellum.forces import ExternalForce, StericRepulsion
from flagellum.hydro.base import mobility_is_symmetric, mobility_takes_out
from flagellum.rod.kirchhoff import RodParameters
from flagellum.rotations import rotation_matrix
from flagellum.solver.broyden import BroydenResult, bad_broyden
from flagellum.solver.compiled import CompiledBroyden
from flagellum.solver.jacobian import (
    InverseJacobian,
    SelfMobility,
    approximate_jacobian,
)
from flagellum.solver.predictor import EQUAL_STEP_TOLERANCE, PeriodicPredictor
from flagellum.solver.residual import StepCoefficients, StepResidual
from flagellum.state import RodState

#: Scheduled steps without a further halving after which a remembered halving depth is
#: decreased by one (:class:`HalvingSteps`): a twentieth of a beat at 40 steps a beat.
HALVING_RELAX_AFTER = 2


class StepFailure(RuntimeError):
    """A step could not be solved, even as sub-steps."""


@dataclass
class StepReport:
    """What one scheduled step cost.

    Attributes
    ----------
    iterations : int
        Broyden iterations, summed over attempts and sub-steps.
    retries : int
        Number of times the step (or a sub-step) was split in two.
    jacobians : int
        Approximate Jacobians computed.
    unconverged : int
        1 when the step was accepted without meeting the tolerance (only
        ``method = "reference"`` does that, at its iteration cap), else 0.
    depth : int
        The deepest halving of an accepted part: its length is the scheduled step over
        ``2**depth`` (0: taken whole).
    """

    iterations: int = 0
    retries: int = 0
    jacobians: int = 0
    unconverged: int = 0
    depth: int = 0


class HalvingSteps:
    """One scheduled step by attempts and halvings, for any stepper.

    A subclass provides ``_attempt(state, step, report)`` (the new state, or ``None``
    when the attempt failed, with the reason in ``last_failure``) and ``max_retries``; the
    state has ``time`` and ``step``. A failed step is split into two half steps that end at
    the same time, recursively, up to ``max_retries`` halvings.

    A subclass that sets ``remembers_halvings`` starts each scheduled step at the depth the
    last ones needed (:meth:`halving_state`): where a step had to be halved, the next one is
    taken directly as ``2**depth`` equal parts, and the depth is decreased by one after
    :data:`HALVING_RELAX_AFTER` scheduled steps that needed no further halving. Where the
    rod folds onto itself and steps fail step after step (k = 2π, S = 2, A ≥ 17.5 of the
    thesis's map), this saves the attempts that were bound to fail, each a Jacobian and
    tens of Broyden iterations; the converged steps are solved to the same tolerance, and
    are never longer than the scheduled step, so the accuracy is the scheduled step's or
    better. A run whose steps never fail is not changed at all.
    """

    max_retries: int
    last_failure: str
    remembers_halvings: bool = False
    _planned_depth: int = 0
    _calm_steps: int = 0

    def halving_state(self) -> dict[str, int]:
        """The remembered halving (for checkpoints): ``depth``, the depth the next
        scheduled step starts at, and ``calm``, the scheduled steps since it last grew."""
        return {"depth": int(self._planned_depth), "calm": int(self._calm_steps)}

    def restore_halving(self, state: dict[str, int] | None) -> None:
        """Restore what :meth:`halving_state` returned (None: nothing remembered)."""
        state = state or {}
        self._planned_depth = int(state.get("depth", 0))
        self._calm_steps = int(state.get("calm", 0))

    def _remember(self, planned: int, report: StepReport) -> None:
        """Update the remembered depth after a scheduled step started at ``planned``."""
        if report.depth > planned:
            self._planned_depth, self._calm_steps = report.depth, 0
            return
        self._calm_steps += 1
        if self._planned_depth > 0 and self._calm_steps >= HALVING_RELAX_AFTER:
            self._planned_depth -= 1
            self._calm_steps = 0

    def _advance_in_parts(self, state, end_time: float, depth: int,
                          report: StepReport) -> object:
        """Advance to ``end_time`` as ``2**depth`` equal parts, each halved further as
        it needs (within ``max_retries`` halvings in all)."""
        if depth == 0:
            return self._advance(state, end_time, 0, report)
        start, parts = state.time, 2**depth
        new = state
        for j in range(1, parts + 1):
            end = end_time if j == parts else start + (end_time - start) * (j / parts)
            new = self._advance(new, end, depth, report)
        return new

    def _advance(self, state, end_time: float, depth: int,
                 report: StepReport) -> object:
        step = end_time - state.time
        new = self._attempt(state, step, report)
        if new is not None:
            new.time = end_time
            report.depth = max(report.depth, depth)
            return new
        if depth >= self.max_retries:
            raise StepFailure(
                f"the step from t = {state.time:.6g} to t = {end_time:.6g} did not converge "
                f"even after {depth} halvings ({self.last_failure})"
            )
        report.retries += 1
        middle = state.time + 0.5 * step
        half = self._advance(state, middle, depth + 1, report)
        return self._advance(half, end_time, depth + 1, report)

    def advance(self, state, end_time: float) -> tuple[object, StepReport]:
        """Take one scheduled step from ``state.time`` to exactly ``end_time``.

        Returns
        -------
        state
            The new state, of the stepper's state type (``step`` incremented by one).
        report : StepReport
            Iterations, retries and Jacobians of the step.

        Raises
        ------
        StepFailure
            If the step fails even after ``max_retries`` halvings.
        """
        if not end_time > state.time:
            raise ValueError(f"end_time {end_time!r} must be after the state's time {state.time!r}")
        report = StepReport()
        new = state
        planned = min(self._planned_depth, self.max_retries) if self.remembers_halvings else 0
        for time in self._sub_step_ends(state, end_time):
            new = self._advance_in_parts(new, time, planned, report)
        new.step = state.step + 1
        if self.remembers_halvings:
            self._remember(planned, report)
        return new, report

    def _sub_step_ends(self, state, end_time: float) -> list[float]:
        """The times at which the scheduled step to ``end_time`` is taken in parts (the last
        is ``end_time``); one part unless a subclass starts its formula in smaller steps."""
        return [end_time]

    def predictor_state(self) -> dict[str, np.ndarray] | None:
        """The guess's memory beyond the state, for checkpoints (None: none kept)."""
        return None

    def restore_predictor(self, arrays: dict[str, np.ndarray] | None) -> None:
        """Restore what :meth:`predictor_state` returned (nothing to restore here)."""


class Stepper(HalvingSteps):
    """Implicit stepper of an internally driven Kirchhoff rod.

    Parameters
    ----------
    rod : RodParameters
        The filament.
    hydrodynamics : Hydrodynamics
        ``mobility(positions, tangents[, out]) -> (6N, 6N)``.
    driving : Driving
        ``moments(time) -> (N-1, 3)``: the active moments of each step.
    viscosity : float
        ``μ``, for the local (self-mobility) Jacobian.
    tolerance : float
        Accept a step when every residual component is below this (absolute).
    max_iterations : int
        Broyden budget per attempt.
    jacobian : {"full", "local"}
        Approximate Jacobian (see :mod:`flagellum.solver.jacobian`).
    max_retries : int
        How many times a failing step may be halved (the configuration's
        ``[solver] max_retries``, default 6).
    refresh_after : int
        Recompute the full Jacobian before the next step when a step needed more
        iterations than this. Otherwise the inverse Jacobian, as Broyden's updates
        left it, is carried to the next step. (The local one is recomputed every step.)
        Default 8: at N = 50 a Jacobian costs 8–18 iterations, and the carried inverse
        ages by about one iteration a step, so refreshing after 8 rather than 12 takes
        7.3 instead of 9.1 residual evaluations a step for 0.17 instead of 0.11
        Jacobians (``benchmarks/README.md``); where a step stops does not depend on it.
    refresh_after_periodic : int
        The same after a step whose guess came from one beat earlier and was much closer
        than the polynomial one (:attr:`PeriodicPredictor.periodic`). Default 5: that
        guess starts Broyden 10³ times closer, where a fresh Jacobian converges in one or
        two iterations and a stale one only slowly (3.2 iterations and 0.125 Jacobians a
        step against 4.6 and 0.085 with 8: a beat 30 % cheaper at S = 9, A = 15, k = 4π).
    local_hydrodynamics : object, optional
        Mobility for the ``"local"`` Jacobian; defaults to the isolated-sphere one.
    driving_at_end : bool
        Evaluate the active moments at the end of each step instead of its start
        (the reference's choice).
    forces : sequence of ExternalForce, optional
        External forces on the segments; default the rod's steric repulsion
        (``rod.steric_strength``), as the reference has it.
    compiled : bool
        Solve built-in models in the compiled kernel (default); False forces the
        Python iteration (for tests and new models).
    steric_jacobian : bool
        Carry the restoring part of the steric repulsion of segments in contact in the
        approximate Jacobian (default; :func:`flagellum.solver.jacobian._steric_pairs`).
        With a positive mobility this takes Broyden from 101 to 45 iterations a step, and
        the halvings from 267 to 161 in 8 beats, where the rod folds onto itself
        (S = 2, A = 20, k = 2π: 1.9× faster). With the authors' couplings, whose
        mobility of overlapping segments is not positive, it made 5 of 7 starts at
        A >= 22.5 (k = 2π) fail within 1.3 beats against 3 of 7 without, so
        :func:`~flagellum.problem.kirchhoff_stepper` turns it off for them.
    order : {2, 3}
        Order of the multistep formula after the first steps: the thesis's BDF2 (2) or the
        BDF3 (3; :meth:`~flagellum.solver.residual.StepResidual.prepare_step`).
    """

    remembers_halvings = True

    def __init__(
        self,
        rod: RodParameters,
        hydrodynamics,
        driving: Driving,
        *,
        viscosity: float,
        tolerance: float,
        max_iterations: int,
        jacobian: str = "full",
        max_retries: int,
        refresh_after: int = 8,
        refresh_after_periodic: int = 5,
        local_hydrodynamics=None,
        driving_at_end: bool = False,
        forces: Sequence[ExternalForce] | None = None,
        compiled: bool = True,
        steric_jacobian: bool = True,
        order: int = 2,
    ) -> None:
        if jacobian not in ("full", "local"):
            raise ValueError(f"jacobian must be 'full' or 'local', not {jacobian!r}")
        if order not in (2, 3):
            raise ValueError(f"order must be 2 or 3, not {order!r}")
        self.order = order
        self.rod = rod
        self.driving = driving
        self.tolerance = tolerance
        self.max_iterations = max_iterations
        self.jacobian = jacobian
        self.max_retries = max_retries
        self.refresh_after = refresh_after
        self.refresh_after_periodic = refresh_after_periodic
        self.steric_jacobian = steric_jacobian
        self.driving_at_end = driving_at_end
        if forces is None:
            forces = [StericRepulsion(rod.radius, rod.steric_strength)]
        self.forces = list(forces)
        self.hydrodynamics = hydrodynamics
        self.residual = StepResidual(rod, hydrodynamics, self.forces)
        self.compiled = CompiledBroyden.build(self.residual, hydrodynamics, self.forces) \
            if compiled else None
        if jacobian == "full":
            self._jacobian_mobility = hydrodynamics
        else:
            self._jacobian_mobility = local_hydrodynamics or SelfMobility(
                rod.segments, rod.radius, viscosity
            )
        # the Jacobian's own residual: its buffers hold the linearisation point (only its
        # configuration is used; the mobility is frozen in ``_jacobian_matrix``)
        self._jacobian_residual = StepResidual(rod, hydrodynamics, self.forces)
        # buffers reused at every refresh (fresh 720 KB arrays at N = 50 cost their page
        # faults): the mobility, its Fortran-ordered copy, and the Jacobian, which the LU
        # factorisation then overwrites (the previous inverse is discarded at a refresh)
        size = 6 * rod.segments
        self._jacobian_matrix = np.empty((size, size))
        self._jacobian_matrix_f = np.empty((size, size), order="F")
        self._jacobian_buffer = np.empty((size, size), order="F")
        self._mobility_takes_out = mobility_takes_out(self._jacobian_mobility)
        # a mobility symmetric to the last bit (the model says so) is its own Fortran-ordered
        # copy: the Jacobian then needs no transposing copy (50 µs a refresh at N = 50)
        self._mobility_symmetric = mobility_is_symmetric(self._jacobian_mobility)
        self.inverse: InverseJacobian | None = None
        self._stale = True
        n = rod.segments
        # the guess from one beat earlier, where the driving has a period
        self.predictor = PeriodicPredictor(
            getattr(driving, "period", None),
            (slice(0, 3), slice(3, 3 + 3 * n), slice(3 + 3 * n, 6 * n)))

    def predictor_state(self) -> dict[str, np.ndarray] | None:
        """The periodic predictor's history (:meth:`PeriodicPredictor.arrays`)."""
        return self.predictor.arrays()

    def restore_predictor(self, arrays: dict[str, np.ndarray] | None) -> None:
        """Restore the history returned by :meth:`predictor_state` (for resuming)."""
        self.predictor.restore(arrays)

    @staticmethod
    def _unknowns(state: RodState) -> np.ndarray:
        """The state's step unknowns ``(r₁, u, λ)``, shape (6N,)."""
        return np.concatenate((state.positions[0], state.increments.reshape(-1),
                               state.constraint_forces.reshape(-1)))

    # -- Jacobian management -------------------------------------------------
    def jacobian_state(self) -> tuple[dict[str, np.ndarray] | None, float, bool]:
        """What the next step needs of the Jacobian: ``(arrays, β h, stale)``."""
        if self.inverse is None:
            return None, 0.0, True
        return self.inverse.arrays(), self.inverse.step, self._stale

    def restore_jacobian(self, arrays: dict[str, np.ndarray] | None, step: float,
                         stale: bool) -> None:
        """Restore the state returned by :meth:`jacobian_state` (for resuming)."""
        self.inverse = None if arrays is None else InverseJacobian.from_arrays(arrays, step)
        self._stale = bool(stale) or arrays is None

    def _refresh(self, guess: np.ndarray, report: StepReport) -> None:
        r = self.residual
        j = self._jacobian_residual
        j.prepare(r.old_quaternions, r.old_positions, r.older_positions, r.old_increments,
                  r.active_moments, r.coefficients)
        j.configure(guess)
        if self._mobility_takes_out:
            self._jacobian_mobility.mobility(j.positions, j.tangents, out=self._jacobian_matrix)
        else:
            self._jacobian_matrix[:] = self._jacobian_mobility.mobility(j.positions, j.tangents)
        if self._mobility_symmetric:
            mobility = self._jacobian_matrix.T  # Fortran-ordered view, equal to the matrix
        else:
            self._jacobian_matrix_f[:] = self._jacobian_matrix
            mobility = self._jacobian_matrix_f
        jac = approximate_jacobian(j, guess, mobility,
                                   steric=self.steric_jacobian, out=self._jacobian_buffer,
                                   configured=True)
        c = r.coefficients
        self.inverse = None  # its LU lived in the buffer the factorisation now overwrites
        self.inverse = InverseJacobian.factorise(jac, c.beta * c.step, overwrite=True)
        self._stale = False
        report.jacobians += 1

    def _needs_refresh(self, coefficients: StepCoefficients) -> bool:
        if self.inverse is None or self._stale or self.jacobian == "local":
            return True
        if self.inverse.full:
            return True
        # The Jacobian is only a starting approximation, improved by Broyden's updates:
        # refresh it when the effective step β h has changed by more than 20 %.
        bh = coefficients.beta * coefficients.step
        return abs(self.inverse.step - bh) > 0.2 * bh

    # -- stepping -------------------------------------------------------------
    def _sub_step_ends(self, state: RodState, end_time: float) -> list[float]:
        """The BDF3's first scheduled step is taken as parts of 1/8, 1/8, 1/4 and 1/2 of it.

        The first part is backward Euler, whose local error (second order in its step) would
        otherwise stay in the run as a second-order global error; on an eighth of the step it
        is 64 times smaller. The later parts grow by at most 2 (the BDF2 is zero-stable up to
        1 + √2); the next scheduled step, twice the last part, is a BDF2 step
        (:data:`~flagellum.solver.residual.BDF3_MAX_GROWTH`) and the BDF3 follows.
        """
        if self.order != 3 or state.last_dt > 0.0:
            return [end_time]
        step = end_time - state.time
        return [state.time + f * step for f in (0.125, 0.25, 0.5)] + [end_time]

    def _guess(self, state: RodState, coefficients: StepCoefficients) -> np.ndarray:
        """Extrapolation of ``r₁``, ``u`` and ``λ`` from the last steps.

        Quadratic in ``u`` and ``λ`` (``3 y_n − 3 y_{n−1} + y_{n−2}``) when the step and the
        three before it are equal, which is the run's usual case, else linear from the last
        two (``r₁`` is linear always: a quadratic one changes nothing). The reference
        extrapolates ``r₁`` and ``u`` linearly and keeps ``λ``. The guess changes the
        iterations, not the converged step: at 40 steps a beat the quadratic saves 8 % of
        them (S = 9, A = 15, k = 4π and S = 2, A = 5, k = 2π).
        """
        n = self.rod.segments
        x = np.empty(6 * n)
        lam = state.constraint_forces
        if state.last_dt > 0.0:
            rho = coefficients.step / state.last_dt
            r1 = state.positions[0] + rho * (state.positions[0] - state.previous_positions[0])
            if self._equal_steps(state, coefficients.step):
                u = 3.0 * (state.increments - state.previous_increments) \
                    + state.earlier_increments
                lam = 3.0 * (lam - state.previous_constraint_forces) \
                    + state.earlier_constraint_forces
            elif state.previous_dt > 0.0:
                u = rho * (2.0 * state.increments - state.previous_increments)
                lam = lam + rho * (lam - state.previous_constraint_forces)
            else:
                u = rho * 2.0 * state.increments
        else:
            r1 = state.positions[0]
            u = np.zeros((n, 3))
        x[:3] = r1
        x[3 : 3 + 3 * n] = u.reshape(-1)
        x[3 + 3 * n :] = lam.reshape(-1)
        return x

    @staticmethod
    def _equal_steps(state: RodState, step: float) -> bool:
        """Whether ``step`` and the three (sub-)steps before it are equal (to
        :data:`~flagellum.solver.predictor.EQUAL_STEP_TOLERANCE`, 1e-9) and the state holds
        the third point of the quadratic predictor."""
        if state.earlier_increments is None or state.earlier_constraint_forces is None:
            return False
        tol = EQUAL_STEP_TOLERANCE * step
        return (abs(state.last_dt - step) <= tol and abs(state.previous_dt - step) <= tol
                and abs(state.earlier_dt - step) <= tol)

    def _solve(self, guess: np.ndarray) -> BroydenResult:
        """Broyden on the prepared step: compiled for built-in models, else in Python."""
        if self.compiled is not None:
            return self.compiled.solve(guess, self.inverse, self.tolerance, self.max_iterations)
        return bad_broyden(self.residual, guess, self.inverse, self.tolerance,
                           self.max_iterations)

    def _attempt(self, state: RodState, step: float, report: StepReport) -> RodState | None:
        n = self.rod.segments
        coefficients = self.residual.prepare_step(
            state, step,
            self.driving.moments(state.time + step if self.driving_at_end else state.time),
            self.order)
        guess = self._guess(state, coefficients)
        periodic = self.predictor.applies(step)  # else no bookkeeping (about 15 µs a step)
        if periodic:
            start = self._unknowns(state)
            frame = np.empty((3, 3))  # the first segment's, in which the predictor keeps steps
            rotation_matrix(state.quaternions[0], frame)
            origin = state.positions[0]
            guess = self.predictor.guess(start, step, guess, frame, origin)
        fresh = False
        if self._needs_refresh(coefficients):
            self._refresh(guess, report)
            fresh = True
        result = self._solve(guess)
        report.iterations += result.iterations
        if not result.converged and not fresh:
            self._refresh(guess, report)
            result = self._solve(guess)
            report.iterations += result.iterations
        if not result.converged:
            self._stale = True
            self.last_failure = result.reason
            return None
        limit = self.refresh_after_periodic if periodic and self.predictor.periodic \
            else self.refresh_after
        if result.iterations > limit:
            self._stale = True
        x = result.solution
        # Both solves return the iterate their last residual was evaluated at, so the
        # residual's buffers already hold its configuration (no second ``configure``).
        new = RodState(
            time=state.time + step,
            step=state.step,
            positions=self.residual.positions.copy(),
            quaternions=self.residual.quaternions.copy(),
            previous_positions=state.positions.copy(),
            earlier_positions=state.previous_positions.copy(),
            increments=x[3 : 3 + 3 * n].reshape(n, 3).copy(),
            previous_increments=state.increments.copy(),
            constraint_forces=x[3 + 3 * n :].reshape(n - 1, 3).copy(),
            previous_constraint_forces=state.constraint_forces.copy(),
            last_dt=step,
            previous_dt=state.last_dt,
            earlier_increments=state.previous_increments,
            earlier_constraint_forces=state.previous_constraint_forces,
            earlier_dt=state.previous_dt,
        )
        if periodic:
            self.predictor.record(start, self._unknowns(new), step, frame, origin)
        return new

