"""The linear operator against the nonlinear 3D solver: a finite-difference linearisation.

:func:`solver_response` starts the full 3D simulator (:mod:`flagellum.solver`, the same
``Stepper`` that ``flagellum simulate`` uses) from the planar state at ``t0`` tilted by
``± ε y0`` (``q_n → q_n exp(ε(α_n d1 + β_n d2))``, ``z_1 = ±ε z_1``), runs both one stretch
of time, reads the out-of-plane state ``(z_1, α_n = d2_n·e_z, β_n = −d1_n·e_z)`` of each
and returns their difference over ``2ε``: the solver's own linear response, odd in ``ε``
(the in-plane motion is even and drops out), with an ``O(ε²)`` error.
"""

from __future__ import annotations

import numpy as np

from flagellum.config import SimulationConfig
from flagellum.planar.orbit import PeriodicOrbit
from flagellum.problem import build_stepper
from flagellum.rotations import exp_map_many, frames, quat_mul_many
from flagellum.state import RodState


def tilted_state(orbit: PeriodicOrbit, time: float, y: np.ndarray) -> RodState:
    """The 3D solver's state (no history) of the planar beat at ``time`` tilted by ``y``.

    ``q_n = q_z(θ_n) exp(α_n d1 + β_n d2)``, ``r_1 = (x_1, y_1, z_1)``, centres by the robot
    arm; ``y = (z_1, α, β)`` of shape (2N + 1,).
    """
    rod = orbit.rod
    n = rod.segments
    base = orbit.solution(time)
    theta = base[2:]
    quats = np.zeros((n, 4))
    quats[:, 0] = np.cos(0.5 * theta)
    quats[:, 3] = np.sin(0.5 * theta)
    tilt = np.zeros((n, 3))
    tilt[:, 0] = y[1:n + 1]
    tilt[:, 1] = y[n + 1:]
    quats = quat_mul_many(quats, exp_map_many(tilt))
    tangents = frames(quats)[:, :, 0]
    pos = np.empty((n, 3))
    pos[0] = [base[0], base[1], y[0]]
    pos[1:] = pos[0] + np.cumsum(0.5 * rod.spacing * (tangents[:-1] + tangents[1:]), axis=0)
    state = RodState.at_rest(pos, quats)
    state.time = time
    return state


def _out_of_plane(state: RodState) -> np.ndarray:
    f = frames(state.quaternions)
    return np.concatenate([[state.positions[0, 2]], f[:, 2, 1], -f[:, 2, 0]])


def solver_response(cfg: SimulationConfig, orbit: PeriodicOrbit, y0: np.ndarray,
                    duration: float, steps: int, epsilon: float = 1e-6) -> np.ndarray:
    """Finite-difference linear response of the 3D solver to the perturbation ``y0``.

    Parameters
    ----------
    cfg : SimulationConfig
        The configuration of ``orbit`` (its ``[solver]`` settings are used; set a tight
        ``tolerance``).
    orbit : PeriodicOrbit
        The planar beat; the runs start from its state at ``orbit.start``.
    y0 : ndarray, shape (2N + 1,)
        Out-of-plane perturbation ``(z_1, α, β)``.
    duration : float
        How long to run (time).
    steps : int
        Equal solver steps over ``duration`` (the multistep formula of ``cfg``'s
        ``[time] order``, from a backward-Euler first step).
    epsilon : float, default 1e-6
        Finite-difference amplitude (rad for ``α, β``).

    Returns
    -------
    ndarray, shape (2N + 1,)
        ``(y(+ε) − y(−ε)) / 2ε`` after ``duration``.
    """
    ends = []
    for sign in (1.0, -1.0):
        stepper = build_stepper(cfg)
        state = tilted_state(orbit, orbit.start, sign * epsilon * y0)
        for k in range(1, steps + 1):
            state, _ = stepper.advance(state, orbit.start + duration * k / steps)
        ends.append(_out_of_plane(state))
    return (ends[0] - ends[1]) / (2.0 * epsilon)
