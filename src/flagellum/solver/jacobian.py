"""Approximate Jacobians of the step residual, to start Broyden's iteration.

Two approximations (the converged step does not depend on which is used):

* ``"full"``: the finite-difference Jacobian of the full residual, hydrodynamic
  coupling included. Broyden then converges in a few iterations even at large
  steps, and the (factorised) matrix can be reused over many steps.
* ``"local"``: the finite-difference Jacobian of the residual with the mobility
  replaced by the isolated-sphere self mobility, ``v = F/(6πμa)``,
  ``ω = T/(8πμa³)`` (the approximation behind the thesis's analytic Jacobian,
  appendix 10.3, where ``2Δt/3 · 1/(6πμa) = Δt/(9πμa)``), or by the RFT drag
  itself for RFT.
"""

from __future__ import annotations

import numpy as np

from flagellum.solver.residual import StepResidual


class SelfMobility:
    """Isolated-sphere mobility: ``v = F / (6πμa)``, ``ω = T / (8πμa³)`` (block diagonal)."""

    def __init__(self, segments: int, radius: float, viscosity: float) -> None:
        diag = np.tile(
            np.r_[np.full(3, 1.0 / (6 * np.pi * viscosity * radius)),
                  np.full(3, 1.0 / (8 * np.pi * viscosity * radius**3))],
            segments,
        )
        self._matrix = np.diag(diag)

    def mobility(self, positions: np.ndarray, tangents: np.ndarray) -> np.ndarray:
        """The constant (6N, 6N) self-mobility matrix."""
        return self._matrix


def finite_difference_jacobian(residual: StepResidual, unknowns: np.ndarray) -> np.ndarray:
    """Forward-difference Jacobian ``∂f/∂X`` (6N, 6N) of ``residual`` at ``unknowns`` (6N,).

    Steps are ``1e-7 max(1, |X_i|)`` for every unknown: the residual is linear in
    the constraint forces, and smooth (of order one in length units) in the rest.
    """
    x = np.array(unknowns, dtype=float)
    f0 = residual(x).copy()
    n = x.size
    jac = np.empty((n, n))
    buf = np.empty(n)
    for i in range(n):
        step = 1e-7 * max(1.0, abs(x[i]))
        xi = x[i]
        x[i] = xi + step
        residual(x, out=buf)
        jac[:, i] = (buf - f0) / step
        x[i] = xi
    return jac
