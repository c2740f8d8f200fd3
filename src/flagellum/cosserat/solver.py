"""One implicit step of the Cosserat rod: the 9N−3 equations of thesis §8.3 and their solve.

Unknowns ``X`` (9N−3): the first centre ``r_1`` (3), the material-frame increments
``u1_n`` (3N), the tangent increments ``u2_j`` (3(N−1)), the tensions ``T_j``
(N−1) and the tangent rotation rates ``(Θ_n, Θ_b)_j`` (2(N−1)). Equations
(9N−3), with the multistep coefficients of :class:`flagellum.solver.residual.StepCoefficients`:

* positions (3N): ``r_n(X) − a₁ r_n(t) − a₂ r_n(t−h') − β h v_n`` (eqs. 8.25, 8.28);
* material frames (3N): ``u1_n − c u1_n(t) − β h dexp⁻¹_{u1_n}(ω_n)`` (eq. 8.26);
* tangents (3(N−1)): ``u2_j − c u2_j(t) − β h dexp⁻¹_{u2_j}(Θ_j)`` with
  ``Θ_j = Θ_n n_j + Θ_b b_j`` (``Θ_t = 0``, eqs. 8.4–8.6, 8.27),

``(v, ω) = M (F, T)`` from any hydrodynamics object's public ``mobility`` (RPY
free/wall, either tensor set; RFT free/wall), given the segment axes ``d1`` as
tangents. Broyden's method (:func:`flagellum.solver.broyden.bad_broyden`) solves
it on an inverse Jacobian computed by finite differences with the mobility frozen at
the initial guess (:class:`flagellum.solver.jacobian.InverseJacobian`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, fields
from typing import ClassVar

import numba
import numpy as np

from flagellum.cosserat.axoneme import SlidingControl
from flagellum.cosserat.store import frame_variables
from flagellum.forces import ExternalForce, StericRepulsion
from flagellum.rod.cosserat import (
    CosseratGeometry,
    ShearStiffness,
    active_joint_moments,
    add_joint_forces,
    add_joint_moments,
    joint_forces,
    midpoint_quaternions,
    place,
    sliding_displacement,
)
from flagellum.rod.kirchhoff import RodParameters, segment_forces
from flagellum.rotations import dexp_inv, exp_map_many, quat_mul_many, rotation_matrix
from flagellum.solver.broyden import bad_broyden
from flagellum.solver.jacobian import InverseJacobian, finite_difference_jacobian
from flagellum.solver.residual import StepCoefficients
from flagellum.solver.stepper import HalvingSteps, StepReport
from flagellum.store import ExtraVariables


@numba.njit(cache=True)
def _orientation_rows(u: np.ndarray, old: np.ndarray, w: np.ndarray, c: float, bh: float,
                      out: np.ndarray) -> None:
    """``out_i = u_i − c old_i − bh dexp⁻¹_{u_i}(w_i)`` for rows of (M, 3) arrays."""
    g = np.empty(3)
    for i in range(u.shape[0]):
        dexp_inv(u[i], w[i], g)
        for k in range(3):
            out[i, k] = u[i, k] - c * old[i, k] - bh * g[k]


@dataclass
class CosseratState:
    """Everything the next step of the Cosserat rod depends on.

    Attributes
    ----------
    time : float
        Current time.
    step : int
        Scheduled steps taken.
    positions, previous_positions, earlier_positions : ndarray, shape (N, 3)
        Centres now, one and two (sub-)steps earlier (length).
    quaternions : ndarray, shape (N, 4)
        Material-frame orientations ``q1``.
    tangent_quaternions : ndarray, shape (N-1, 4)
        Tangent orientations ``q2``.
    increments, previous_increments : ndarray, shape (N, 3)
        ``u1`` of the last two (sub-)steps.
    tangent_increments, previous_tangent_increments : ndarray, shape (N-1, 3)
        ``u2`` of the last two (sub-)steps.
    tension, previous_tension : ndarray, shape (N-1,)
        ``T`` of the last two (sub-)steps (force).
    tangent_rates, previous_tangent_rates : ndarray, shape (N-1, 2)
        ``(Θ_n, Θ_b)`` of the last two (sub-)steps (1/time).
    sliding, previous_sliding : ndarray, shape (N,)
        ``Δ`` now and one (sub-)step earlier (length).
    active_force, previous_active_force : ndarray, shape (N,)
        ``f^a`` now and one (sub-)step earlier (force / length).
    shear : ndarray, shape (N-1, 3)
        ``σ`` along the joint frame ``(d1, d2, d3)`` now.
    last_dt, previous_dt : float
        Sizes of the last two (sub-)steps (0 before the first).

    Notes
    -----
    A run's checkpoint holds every field (:mod:`flagellum.store.checkpoint`, as the
    state model named :attr:`CHECKPOINT_MODEL`), so that ``--resume`` continues exactly.
    """

    #: the name of this state in a run's checkpoint (``state_model``)
    CHECKPOINT_MODEL: ClassVar[str] = "cosserat"

    time: float
    step: int
    positions: np.ndarray
    previous_positions: np.ndarray
    earlier_positions: np.ndarray
    quaternions: np.ndarray
    tangent_quaternions: np.ndarray
    increments: np.ndarray
    previous_increments: np.ndarray
    tangent_increments: np.ndarray
    previous_tangent_increments: np.ndarray
    tension: np.ndarray
    previous_tension: np.ndarray
    tangent_rates: np.ndarray
    previous_tangent_rates: np.ndarray
    sliding: np.ndarray
    previous_sliding: np.ndarray
    active_force: np.ndarray
    previous_active_force: np.ndarray
    shear: np.ndarray
    last_dt: float = 0.0
    previous_dt: float = 0.0

    @classmethod
    def at_rest(cls, first_position: np.ndarray, quaternions: np.ndarray, spacing: float,
                control: SlidingControl | None = None) -> CosseratState:
        """Unsheared start at ``t = 0`` with no history (the first step is backward Euler).

        The tangents start on the Kirchhoff chords (``q2_j = q_mid,j``, so ``σ = 0`` and the
        centres are the Kirchhoff robot arm's); the sliding is that of the shape and the
        active force the steady ``β Δ`` of it (zero without sliding control).
        """
        q = np.array(quaternions, dtype=float)
        n = q.shape[0]
        q2 = midpoint_quaternions(q)
        geom = place(np.asarray(first_position, dtype=float), q, q2, spacing)
        if control is None:
            sliding = np.zeros(n)
            force = np.zeros(n)
        else:
            sliding = sliding_displacement(geom, control.axoneme_diameter, control.basal_sliding)
            force = control.rest_force(sliding)
        z3 = np.zeros((n, 3))
        zj = np.zeros((n - 1, 3))
        return cls(
            time=0.0, step=0, positions=geom.positions, previous_positions=geom.positions.copy(),
            earlier_positions=geom.positions.copy(),
            quaternions=q, tangent_quaternions=q2, increments=z3, previous_increments=z3.copy(),
            tangent_increments=zj, previous_tangent_increments=zj.copy(),
            tension=np.zeros(n - 1), previous_tension=np.zeros(n - 1),
            tangent_rates=np.zeros((n - 1, 2)), previous_tangent_rates=np.zeros((n - 1, 2)),
            sliding=sliding, previous_sliding=sliding.copy(), active_force=force,
            previous_active_force=force.copy(), shear=np.zeros((n - 1, 3)),
        )

    def copy(self) -> CosseratState:
        """A deep copy."""
        return CosseratState(**{f.name: (getattr(self, f.name).copy()
                                         if isinstance(getattr(self, f.name), np.ndarray)
                                         else getattr(self, f.name)) for f in fields(self)})


class CosseratResidual:
    """Residual ``f(X)`` (9N−3,) of one implicit step of the Cosserat rod.

    Parameters
    ----------
    rod : RodParameters
        Segments, radius, spacing, bending and twist stiffness, steric strength.
    shear_stiffness : ShearStiffness
        ``S_2, S_3`` (force).
    hydrodynamics : Hydrodynamics
        ``mobility(positions (N, 3), tangents (N, 3)) -> (6N, 6N)`` (a new array, or
        :class:`flagellum.hydro.Hydrodynamics`'s ``out``).
    control : SlidingControl, optional
        The sliding-controlled axoneme; None for none (prescribed moments only).
    forces : sequence of ExternalForce, optional
        External forces on the segments (:mod:`flagellum.forces`), as for the Kirchhoff
        rod's stepper; default the rod's steric repulsion (``rod.steric_strength``).
    """

    def __init__(self, rod: RodParameters, shear_stiffness: ShearStiffness, hydrodynamics,
                 control: SlidingControl | None = None,
                 forces: Sequence[ExternalForce] | None = None) -> None:
        n = rod.segments
        self.rod = rod
        self.forces = ([StericRepulsion(rod.radius, rod.steric_strength)] if forces is None
                       else list(forces))
        self.shear_stiffness = shear_stiffness
        self.hydrodynamics = hydrodynamics
        self.control = control
        self.size = 9 * n - 3
        self.frozen_mobility: np.ndarray | None = None
        self.prescribed_moments = np.zeros((n - 1, 3))
        self.coefficients = StepCoefficients.backward_euler(1.0)
        self.state: CosseratState | None = None
        self._older_positions = np.empty((n, 3))
        self._older_sliding = np.empty(n)
        self._older_force = np.empty(n)
        self.force_torque = np.empty((n, 6))
        self.geometry: CosseratGeometry | None = None
        self.sliding = np.zeros(n)
        self.active_force = np.zeros(n)
        self.velocities = np.zeros(6 * n)
        #: external forces (N, 3) on the segments (force), e.g. loads of a static test
        self.external_forces = np.zeros((n, 3))
        #: a clamped base: ``(k_r, k_θ, r⁰ (3,), frame⁰ (3, 3))`` holding segment 1 at ``r⁰``
        #: with force ``−k_r (r_1 − r⁰)`` and its frame at ``frame⁰`` with torque
        #: ``(k_θ/2) Σ_a d_a × d_a⁰``; None for a free base (see :meth:`clamp_base`)
        self.clamp: tuple[float, float, np.ndarray, np.ndarray] | None = None

    # -- layout of X -----------------------------------------------------------
    def split(self, x: np.ndarray) -> tuple[np.ndarray, ...]:
        """Views ``(r_1, u1 (N,3), u2 (N-1,3), T (N-1,), Θ (N-1,2))`` of ``x`` (9N−3,)."""
        n = self.rod.segments
        i = 3
        u1 = x[i:i + 3 * n].reshape(n, 3)
        i += 3 * n
        u2 = x[i:i + 3 * (n - 1)].reshape(n - 1, 3)
        i += 3 * (n - 1)
        tension = x[i:i + n - 1]
        i += n - 1
        theta = x[i:i + 2 * (n - 1)].reshape(n - 1, 2)
        return x[:3], u1, u2, tension, theta

    def join(self, first, u1, u2, tension, theta) -> np.ndarray:
        """Inverse of :meth:`split`."""
        return np.concatenate([np.ravel(first), np.ravel(u1), np.ravel(u2), np.ravel(tension),
                               np.ravel(theta)])

    # -- step context -----------------------------------------------------------
    def prepare_step(self, state: CosseratState, step: float,
                     prescribed_moments: np.ndarray) -> StepCoefficients:
        """Set the history, prescribed moments and coefficients of the step from ``state``.

        Backward Euler when ``state`` has no previous step, else variable-step BDF2.
        """
        if state.last_dt > 0.0:
            c = StepCoefficients.bdf2(step, state.last_dt)
            self._older_positions[:] = state.previous_positions
            self._older_sliding[:] = state.previous_sliding
            self._older_force[:] = state.previous_active_force
        else:
            c = StepCoefficients.backward_euler(step)
            self._older_positions[:] = state.positions
            self._older_sliding[:] = state.sliding
            self._older_force[:] = state.active_force
        self.state = state
        self.coefficients = c
        self.prescribed_moments[:] = prescribed_moments
        self.frozen_mobility = None
        return c

    def configure(self, x: np.ndarray) -> None:
        """Geometry, sliding, active force and the force/torque (N, 6) of the unknowns ``x``."""
        s = self.state
        rod = self.rod
        first, u1, u2, tension, _ = self.split(x)
        q1 = quat_mul_many(exp_map_many(np.ascontiguousarray(u1)), s.quaternions)
        q2 = quat_mul_many(exp_map_many(np.ascontiguousarray(u2)), s.tangent_quaternions)
        geom = place(first, q1, q2, rod.spacing)
        self.geometry = geom
        self.quaternions = q1
        self.tangent_quaternions = q2
        ft = self.force_torque
        segment_forces(q1, geom.frames, geom.positions, np.zeros((rod.segments - 1, 3)),
                       self.prescribed_moments, rod.spacing, rod.radius, rod.bending_stiffness,
                       rod.twist_stiffness, 0.0, ft)  # steric: one of self.forces
        for force in self.forces:
            force.add(geom.positions, geom.frames, ft)
        add_joint_forces(geom, joint_forces(geom, tension, self.shear_stiffness), rod.spacing, ft)
        ft[:, :3] += self.external_forces
        if self.clamp is not None:
            k_r, k_theta, r0, frame0 = self.clamp
            ft[0, :3] -= k_r * (geom.positions[0] - r0)
            ft[0, 3:] += 0.5 * k_theta * np.cross(geom.frames[0].T, frame0.T).sum(axis=0)
        if self.control is not None:
            k = self.control
            self.sliding = sliding_displacement(geom, k.axoneme_diameter, k.basal_sliding)
            self.active_force = k.force(self.sliding, s.sliding, self._older_sliding,
                                        s.active_force, self._older_force, self.coefficients)
            add_joint_moments(active_joint_moments(geom, self.active_force, k.axoneme_diameter,
                                                   rod.spacing), ft)

    def clamp_base(self, state: CosseratState, translational: float, rotational: float) -> None:
        """Clamp segment 1 where it is in ``state`` (a stiff tether; a clamped basal body).

        Parameters
        ----------
        state : CosseratState
            Where to hold it (its first centre and frame).
        translational : float
            ``k_r`` (force / length), > 0.
        rotational : float
            ``k_θ`` (force × length / rad), > 0.
        """
        if not (translational > 0.0 and rotational > 0.0):
            raise ValueError("clamp stiffnesses must be > 0 (force/length, force·length/rad); "
                             f"got {translational!r}, {rotational!r}")
        frame = np.empty((3, 3))
        rotation_matrix(state.quaternions[0], frame)
        self.clamp = (float(translational), float(rotational), state.positions[0].copy(), frame)

    def mobility(self) -> np.ndarray:
        """The mobility of the configured state (the frozen one while a Jacobian is built)."""
        if self.frozen_mobility is not None:
            return self.frozen_mobility
        g = self.geometry
        return self.hydrodynamics.mobility(g.positions, np.ascontiguousarray(g.frames[:, :, 0]))

    def __call__(self, x: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """Evaluate ``f(X)`` (9N−3,): positions (3N), frames (3N), tangents (3(N−1))."""
        if out is None:
            out = np.empty(self.size)
        n = self.rod.segments
        s = self.state
        c = self.coefficients
        bh = c.beta * c.step
        self.configure(x)
        try:
            m = self.mobility()
        except ValueError:
            out[:] = np.nan  # outside the mobility's domain: retry the step
            return out
        v = m @ self.force_torque.reshape(-1)
        self.velocities = v
        v6 = v.reshape(n, 6)
        g = self.geometry
        _, u1, u2, _, theta = self.split(x)
        out[:3 * n] = (g.positions - c.a1 * s.positions - c.a2 * self._older_positions
                       - bh * v6[:, :3]).ravel()
        _orientation_rows(np.ascontiguousarray(u1), s.increments, np.ascontiguousarray(v6[:, 3:]),
                          c.c, bh, out[3 * n:6 * n].reshape(n, 3))
        t = g.tangents
        d2 = g.joint_frames[:, :, 1]
        normal = np.cross(np.cross(t, d2), t)
        normal /= np.linalg.norm(normal, axis=1, keepdims=True)
        binormal = np.cross(t, normal)
        rate = theta[:, :1] * normal + theta[:, 1:] * binormal
        _orientation_rows(np.ascontiguousarray(u2), s.tangent_increments, rate, c.c, bh,
                          out[6 * n:].reshape(n - 1, 3))
        return out

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        """Forward-difference ``∂f/∂X`` (9N−3, 9N−3) with the mobility frozen at ``x``."""
        x = np.array(x, dtype=float)
        self.frozen_mobility = None
        f0 = self(x).copy()
        try:
            self.frozen_mobility = self.mobility().copy()
        except ValueError as exc:  # the guess is outside the mobility's domain (e.g. a
            # sphere below the wall): no Jacobian there; the step is retried shorter
            raise np.linalg.LinAlgError(f"no Jacobian at the step's guess: {exc}") from exc
        jac = finite_difference_jacobian(self, x, f0)
        self.frozen_mobility = None
        return jac


class CosseratStepper(HalvingSteps):
    """Implicit BDF2/Broyden stepper of the Cosserat rod (same scheme as the Kirchhoff rod's).

    Parameters
    ----------
    rod : RodParameters
        The filament.
    shear_stiffness : ShearStiffness
        ``S_2, S_3`` (force).
    hydrodynamics : Hydrodynamics
        ``mobility(positions, tangents) -> (6N, 6N)``.
    driving : Driving, optional
        Prescribed active moments: ``moments(time) -> (N-1, 3)`` along the joint frame
        (:class:`flagellum.driving.Driving`); None for none.
    control : SlidingControl, optional
        Sliding-controlled axoneme; None for none.
    tolerance : float
        Accept a step when every residual component is below this (absolute).
    max_iterations : int
        Broyden budget per attempt.
    max_retries : int
        Halvings allowed for a failing step.
    driving_at_end : bool
        Prescribed moments at the end of the step instead of its start.
    forces : sequence of ExternalForce, optional
        External forces (:mod:`flagellum.forces`); default the rod's steric repulsion.

    Attributes
    ----------
    state_type : type
        :class:`CosseratState`, the state it steps (what a run's checkpoint holds).
    frame_variables : ExtraVariables
        Its per-frame variables beyond the positions and orientations (sliding, active
        force, shear: :mod:`flagellum.cosserat.store`).
    """

    state_type: ClassVar[type] = CosseratState

    @property
    def frame_variables(self) -> ExtraVariables:
        """The run file's extra per-frame variables of this rod."""
        return frame_variables(self.rod.segments)

    def __init__(self, rod: RodParameters, shear_stiffness: ShearStiffness, hydrodynamics,
                 driving=None, control: SlidingControl | None = None, *, tolerance: float = 1e-8,
                 max_iterations: int = 100, max_retries: int = 6,
                 driving_at_end: bool = False,
                 forces: Sequence[ExternalForce] | None = None) -> None:
        self.rod = rod
        self.driving = driving
        self.tolerance = tolerance
        self.max_iterations = max_iterations
        self.max_retries = max_retries
        self.driving_at_end = driving_at_end
        self.residual = CosseratResidual(rod, shear_stiffness, hydrodynamics, control, forces)
        self.inverse: InverseJacobian | None = None
        self.last_failure = ""

    def jacobian_state(self) -> tuple[dict[str, np.ndarray] | None, float, bool]:
        """What the next step needs of the Jacobian: ``(arrays, β h, stale)``.

        ``arrays`` (:meth:`InverseJacobian.arrays`) is the inverse Jacobian with its
        Broyden corrections, which the next step starts from (None, stale, when there
        is none and the next step computes one); for a run's checkpoint.
        """
        if self.inverse is None:
            return None, 0.0, True
        return self.inverse.arrays(), self.inverse.step, False

    def restore_jacobian(self, arrays: dict[str, np.ndarray] | None, step: float,
                         stale: bool) -> None:
        """Restore the state returned by :meth:`jacobian_state` (for resuming)."""
        self.inverse = None
        if arrays is not None and not stale:
            self.inverse = InverseJacobian.from_arrays(arrays, step)

    def _moments(self, time: float) -> np.ndarray:
        if self.driving is None:
            return np.zeros((self.rod.segments - 1, 3))
        return self.driving.moments(time)

    def _guess(self, state: CosseratState, c: StepCoefficients) -> np.ndarray:
        r = self.residual
        if state.last_dt > 0.0:
            rho = c.step / state.last_dt
            first = state.positions[0] + rho * (state.positions[0] - state.previous_positions[0])
            return r.join(first, rho * state.increments, rho * state.tangent_increments,
                          state.tension + rho * (state.tension - state.previous_tension),
                          state.tangent_rates)
        n = self.rod.segments
        return r.join(state.positions[0], np.zeros((n, 3)), np.zeros((n - 1, 3)),
                      state.tension, state.tangent_rates)

    def _attempt(self, state: CosseratState, step: float, report: StepReport
                 ) -> CosseratState | None:
        r = self.residual
        when = state.time + step if self.driving_at_end else state.time
        c = r.prepare_step(state, step, self._moments(when))
        guess = self._guess(state, c)
        result = None
        for fresh in (False, True):
            if fresh or self.inverse is None or abs(self.inverse.step - c.beta * c.step) > \
                    0.2 * c.beta * c.step or self.inverse.full:
                try:
                    self.inverse = InverseJacobian.factorise(r.jacobian(guess), c.beta * c.step)
                except np.linalg.LinAlgError as exc:
                    self.last_failure = str(exc)
                    return None
                report.jacobians += 1
                fresh = True
            result = bad_broyden(r, guess, self.inverse, self.tolerance, self.max_iterations)
            report.iterations += result.iterations
            if result.converged or fresh:
                break
        if not result.converged:
            self.inverse = None
            self.last_failure = result.reason
            return None
        x = result.solution
        r(x)
        _, u1, u2, tension, theta = r.split(x)
        g = r.geometry
        return CosseratState(
            time=state.time + step, step=state.step, positions=g.positions.copy(),
            previous_positions=state.positions.copy(),
            earlier_positions=state.previous_positions.copy(), quaternions=r.quaternions.copy(),
            tangent_quaternions=r.tangent_quaternions.copy(), increments=u1.copy(),
            previous_increments=state.increments.copy(), tangent_increments=u2.copy(),
            previous_tangent_increments=state.tangent_increments.copy(), tension=tension.copy(),
            previous_tension=state.tension.copy(), tangent_rates=theta.copy(),
            previous_tangent_rates=state.tangent_rates.copy(),
            sliding=(r.sliding.copy() if r.control is not None else state.sliding.copy()),
            previous_sliding=state.sliding.copy(),
            active_force=(r.active_force.copy() if r.control is not None
                          else state.active_force.copy()),
            previous_active_force=state.active_force.copy(),
            shear=g.shear_components.copy(), last_dt=step, previous_dt=state.last_dt,
        )
