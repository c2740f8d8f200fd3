"""``[solver] method = "reference"``: the published solver, step for step.

A replica of the time step of the authors' public MATLAB code (``main_RPY.m``
and ``main_Ani.m`` of ``shibani-veeraragavan/Virtual-Flagellum``, after
Schoeller et al. 2021) on our own compiled residual and mobility kernels
(:class:`flagellum.solver.residual.StepResidual`; the published couplings are
``[fluid] tensors = "authors"``). Each step:

1. **Initial guess** (``InitialGuess.m``): ``r₁ = 2 r₁(t) − r₁(t − Δt)``,
   ``u = 2 u(t) − u(t − Δt)`` (the increments of the last two steps; zero before
   the first), ``λ`` kept from the last step.
2. The residual at the guess, then the **approximate Jacobian** there, exactly as
   the published code builds it (:mod:`flagellum.solver.reference_jacobian`),
   rebuilt and LU-factorised every step.
3. **Bad Broyden** (``main_RPY.m``, Schoeller et al. alg. 2) with its correction
   columns ``C``, ``D`` reset every step: ``ΔX = −H f``, then
   ``C_k = −H f_new``, ``D_k = Δf / |Δf|²``, ``H = J₀⁻¹ + Σ C_k D_kᵀ``.
4. **Acceptance**: every position and Lie-algebra residual component at most the
   tolerance in absolute value.
5. **Cap**: when the iteration count exceeds ``max_iterations`` (``5 N`` by
   default, as published) the last iterate is accepted anyway, after
   ``max_iterations + 1`` iterations; the step is reported as ``unconverged``
   and recorded in the run file (``docs/trajectory-format.md``).

The first step is backward Euler and every later one BDF2 with the fixed step
(``constraint_check_robot_arm.m``); the driving is evaluated at the start of the
step (``ActiveST`` before the loop). There is no retry and no sub-step: a step
whose residual becomes non-finite raises :class:`~flagellum.solver.stepper.StepFailure`
(the published code would carry the NaN on).
"""

from __future__ import annotations

import numba
import numpy as np
from scipy.linalg import lapack

from flagellum.driving import TravellingWave
from flagellum.rod.kirchhoff import RodParameters
from flagellum.solver.broyden import _max_abs
from flagellum.solver.reference_jacobian import reference_jacobian
from flagellum.solver.residual import StepResidual
from flagellum.solver.stepper import StepFailure, StepReport
from flagellum.state import RodState


@numba.njit(cache=True)
def _apply_inverse(j0inv_f: np.ndarray, c: np.ndarray, d: np.ndarray, f: np.ndarray,
                   k: int) -> np.ndarray:
    """``(J₀⁻¹ + Σ_{i<k} c_i d_iᵀ) f`` given ``J₀⁻¹ f``, summed in the published order
    (``apply_inverse_jacobian.m``)."""
    out = j0inv_f.copy()
    for i in range(k):
        s = 0.0
        for j in range(f.shape[0]):
            s += d[i, j] * f[j]
        for j in range(f.shape[0]):
            out[j] += c[i, j] * s
    return out


class ReferenceStepper:
    """The published solver's implicit step (see the module docstring).

    Parameters
    ----------
    rod : RodParameters
        The filament.
    hydrodynamics : object
        ``mobility(positions, tangents) -> (6N, 6N)`` (the published couplings are
        ``tensors = "authors"``).
    driving : TravellingWave
        Active moments, evaluated at the start of each step.
    viscosity : float
        ``μ``, for the approximate Jacobian's isolated-sphere drag.
    tolerance : float
        Accept a step when every residual component is at most this (absolute).
    max_iterations : int
        The cap: after ``max_iterations + 1`` iterations the step is accepted anyway.
    """

    def __init__(self, rod: RodParameters, hydrodynamics, driving: TravellingWave, *,
                 viscosity: float, tolerance: float, max_iterations: int) -> None:
        self.rod = rod
        self.driving = driving
        self.viscosity = float(viscosity)
        self.tolerance = float(tolerance)
        self.max_iterations = int(max_iterations)
        self.residual = StepResidual(rod, hydrodynamics)
        size = 6 * rod.segments
        self._c = np.zeros((self.max_iterations + 2, size))
        self._d = np.zeros((self.max_iterations + 2, size))
        #: optional ``observer(x, f, g, dx, solve)`` called before each update ``x += dx``
        #: (``f`` the residual at ``x``, ``g = J₀⁻¹ f``, ``solve(v) = J₀⁻¹ v``; for studies)
        self.observer = None

    # the published solver carries no Jacobian from step to step
    def jacobian_state(self) -> tuple[None, float, bool]:
        """Nothing to carry: ``(None, 0.0, True)`` (the Jacobian is rebuilt every step)."""
        return None, 0.0, True

    def restore_jacobian(self, arrays, step: float, stale: bool) -> None:  # noqa: ARG002
        """Nothing to restore (the Jacobian is rebuilt every step)."""

    # nor any memory of earlier steps beyond the state (its guess is linear)
    def predictor_state(self) -> None:
        """Nothing to carry: None."""
        return None

    def restore_predictor(self, arrays) -> None:  # noqa: ARG002
        """Nothing to restore."""

    def halving_state(self) -> None:
        """The published solver remembers no halving: None."""
        return None

    def restore_halving(self, state) -> None:  # noqa: ARG002
        """Nothing to restore."""

    def _guess(self, state: RodState) -> np.ndarray:
        n = self.rod.segments
        x = np.empty(6 * n)
        x[:3] = 2.0 * state.positions[0] - state.previous_positions[0]
        x[3:3 + 3 * n] = (2.0 * state.increments - state.previous_increments).reshape(-1)
        x[3 + 3 * n:] = state.constraint_forces.reshape(-1)
        return x

    def jacobian_at(self, guess: np.ndarray, dt: float) -> np.ndarray:
        """The published approximate Jacobian (6N, 6N) at ``guess`` of the prepared step.

        Evaluates the residual at ``guess`` (for the angular velocities there).
        """
        r = self.residual
        r(guess)
        n = self.rod.segments
        omega = r.last_velocities.reshape(n, 6)[:, 3:]
        rod = self.rod
        return reference_jacobian(
            r.frames, guess, omega, r.active_moments, dt=dt, viscosity=self.viscosity,
            radius=rod.radius, spacing=rod.spacing, bending_stiffness=rod.bending_stiffness,
            twist_stiffness=rod.twist_stiffness,
        )

    def prepare(self, state: RodState, step: float) -> np.ndarray:
        """Set up the residual of the step from ``state`` and return the initial guess (6N,)."""
        self.residual.prepare_step(state, step, self.driving.moments(state.time))
        return self._guess(state)

    def advance(self, state: RodState, end_time: float) -> tuple[RodState, StepReport]:
        """Take one step from ``state.time`` to ``end_time``.

        Returns
        -------
        state : RodState
            The accepted state (``step`` incremented by one).
        report : StepReport
            ``iterations`` (Broyden iterations), ``jacobians`` (1, or 0 when the guess
            passed) and ``unconverged``
            (1 when the step was accepted at the cap without meeting the tolerance).

        Raises
        ------
        StepFailure
            If the residual becomes non-finite.
        """
        if not end_time > state.time:
            raise ValueError(f"end_time {end_time!r} must be after the state's time {state.time!r}")
        step = end_time - state.time
        n = self.rod.segments
        r = self.residual
        tol = self.tolerance
        x = self.prepare(state, step)
        f = r(x).copy()
        fmax = _max_abs(f)
        if not np.isfinite(fmax):
            raise StepFailure(f"non-finite residual at the initial guess at t = {state.time:.6g}")
        report = StepReport()
        converged = fmax <= tol
        if not converged:
            # (the published code builds and factorises it also when the guess passes;
            # it is not used then, so it is left out)
            omega = r.last_velocities.reshape(n, 6)[:, 3:].copy()
            rod = self.rod
            jac = reference_jacobian(
                r.frames, x, omega, r.active_moments, dt=step, viscosity=self.viscosity,
                radius=rod.radius, spacing=rod.spacing, bending_stiffness=rod.bending_stiffness,
                twist_stiffness=rod.twist_stiffness,
            )
            lu, piv, info = lapack.dgetrf(np.asfortranarray(jac))
            if info != 0:
                raise StepFailure(f"the approximate Jacobian is singular at t = {state.time:.6g}")
            report.jacobians = 1
            g = lapack.dgetrs(lu, piv, f)[0]
        c, d = self._c, self._d
        it = 0
        f_new = np.empty_like(f)
        while not converged:
            dx = _apply_inverse(g, c, d, f, it)
            np.negative(dx, out=dx)
            if self.observer is not None:
                self.observer(x, f, g, dx, lambda v: lapack.dgetrs(lu, piv, v)[0])
            x += dx
            r(x, out=f_new)
            fmax = _max_abs(f_new)
            if not np.isfinite(fmax):
                raise StepFailure(f"non-finite residual in iteration {it + 1} of the step "
                                  f"from t = {state.time:.6g}")
            converged = fmax <= tol
            it += 1
            y = f_new - f
            g = lapack.dgetrs(lu, piv, f_new)[0]
            c[it - 1] = _apply_inverse(g, c, d, f_new, it - 1)
            np.negative(c[it - 1], out=c[it - 1])
            d[it - 1] = y / float(y @ y)
            f, f_new = f_new, f
            if not converged and it > self.max_iterations:
                report.unconverged = 1
                break
        report.iterations = it
        r.configure(x)
        new = RodState(
            time=end_time,
            step=state.step + 1,
            positions=r.positions.copy(),
            quaternions=r.quaternions.copy(),
            previous_positions=state.positions.copy(),
            earlier_positions=state.previous_positions.copy(),
            increments=x[3:3 + 3 * n].reshape(n, 3).copy(),
            previous_increments=state.increments.copy(),
            constraint_forces=x[3 + 3 * n:].reshape(n - 1, 3).copy(),
            previous_constraint_forces=state.constraint_forces.copy(),
            last_dt=step,
            previous_dt=state.last_dt,
        )
        return new, report
