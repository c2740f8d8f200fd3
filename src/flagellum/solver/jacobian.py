"""Approximate Jacobians of the step residual, and Broyden's inverse built on them.

The residual ``f(X)`` of a step (see :mod:`flagellum.solver.residual`) depends on
the unknowns through the configuration (robot arm, frames, moments, constraint
forces) and through the mobility ``M`` of that configuration. The approximate
Jacobian here is the exact Jacobian of the residual with ``M`` *frozen* at a
chosen matrix ``M₀``:

* ``"full"``: ``M₀`` is the real mobility of the configuration at the initial
  guess, so the approximation carries all the hydrodynamic coupling and misses
  only the slow change of ``M`` with the shape;
* ``"local"``: ``M₀`` is the isolated-sphere self mobility ``1/(6πμa)``,
  ``1/(8πμa³)`` (the approximation behind the thesis's analytic Jacobian,
  appendix 10.3, where ``2Δt/3 · 1/(6πμa) = Δt/(9πμa)``), or the RFT drag.

The constraint-force columns are computed exactly (the residual is linear in
``λ``); the ``r₁`` and ``u`` columns by forward differences of the frozen
residual. The matrix is LU-factorised once; Broyden's rank-one corrections are
kept as vectors on top of the factorisation (:class:`InverseJacobian`), so each
iteration costs one triangular solve pair and ``O(k n)`` for ``k`` corrections.
Where Broyden stops depends only on the residual and the tolerance, never on
this approximation.
"""

from __future__ import annotations

import numba
import numpy as np
from scipy.linalg import lapack

from flagellum.rotations import dexp_inv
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


class FrozenMobility:
    """A fixed mobility matrix, whatever the configuration."""

    def __init__(self, matrix: np.ndarray) -> None:
        self.matrix = matrix

    def mobility(self, positions: np.ndarray, tangents: np.ndarray) -> np.ndarray:
        """The stored (6N, 6N) matrix."""
        return self.matrix


@numba.njit(cache=True)
def _constraint_columns(mobility: np.ndarray, frames: np.ndarray, unknowns: np.ndarray,
                        bh: float, spacing: float, jac: np.ndarray) -> None:
    """Exact ``∂f/∂λ`` columns for a frozen mobility (written into ``jac[:, 3+3N:]``)."""
    n = frames.shape[0]
    size = 6 * n
    half = 0.5 * spacing
    w = np.empty(size)
    u = np.empty(3)
    om = np.empty(3)
    g = np.empty(3)
    for j in range(n - 1):
        for k in range(3):
            # ΔFT of a unit λ_j along e_k: F_j -= e_k, F_{j+1} += e_k,
            # T_j -= (ΔL/2) t_j × e_k, T_{j+1} -= (ΔL/2) t_{j+1} × e_k
            for r in range(size):
                acc = -mobility[r, 6 * j + k] + mobility[r, 6 * (j + 1) + k]
                for seg in (j, j + 1):
                    t0 = frames[seg, 0, 0]
                    t1 = frames[seg, 1, 0]
                    t2 = frames[seg, 2, 0]
                    # t × e_k
                    if k == 0:
                        c0, c1, c2 = 0.0, t2, -t1
                    elif k == 1:
                        c0, c1, c2 = -t2, 0.0, t0
                    else:
                        c0, c1, c2 = t1, -t0, 0.0
                    base = 6 * seg + 3
                    acc -= half * (mobility[r, base] * c0 + mobility[r, base + 1] * c1
                                   + mobility[r, base + 2] * c2)
                w[r] = acc
            col = 3 + 3 * n + 3 * j + k
            for i in range(n):
                for q in range(3):
                    jac[3 * i + q, col] = -bh * w[6 * i + q]
                    u[q] = unknowns[3 + 3 * i + q]
                    om[q] = w[6 * i + 3 + q]
                dexp_inv(u, om, g)
                for q in range(3):
                    jac[3 * n + 3 * i + q, col] = -bh * g[q]


def approximate_jacobian(residual: StepResidual, unknowns: np.ndarray,
                         mobility: np.ndarray) -> np.ndarray:
    """Jacobian (6N, 6N) of ``residual`` at ``unknowns`` with the mobility frozen at ``mobility``.

    Parameters
    ----------
    residual : StepResidual
        A residual prepared with the step's history and driving; its hydrodynamics
        must be a :class:`FrozenMobility` holding ``mobility``.
    unknowns : ndarray, shape (6N,)
        Where to linearise.
    mobility : ndarray, shape (6N, 6N)
        The frozen mobility.

    Returns
    -------
    ndarray, shape (6N, 6N)
    """
    n = residual.rod.segments
    x = np.array(unknowns, dtype=float)
    size = x.size
    jac = np.empty((size, size))
    f0 = residual(x).copy()
    frames = residual.frames.copy()
    buf = np.empty(size)
    for i in range(3 + 3 * n):
        step = 1e-7 * max(1.0, abs(x[i]))
        xi = x[i]
        x[i] = xi + step
        residual(x, out=buf)
        jac[:, i] = (buf - f0) / step
        x[i] = xi
    c = residual.coefficients
    _constraint_columns(mobility, frames, x, c.beta * c.step, residual.rod.spacing, jac)
    return jac


def finite_difference_jacobian(residual: StepResidual, unknowns: np.ndarray) -> np.ndarray:
    """Forward-difference Jacobian ``∂f/∂X`` (6N, 6N) of the full residual (for tests).

    Steps are ``1e-7 max(1, |X_i|)``.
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


@numba.njit(cache=True)
def _add_memory(a: np.ndarray, b: np.ndarray, k: int, v: np.ndarray, out: np.ndarray) -> None:
    for m in range(k):
        s = 0.0
        for i in range(v.shape[0]):
            s += b[m, i] * v[i]
        for i in range(v.shape[0]):
            out[i] += s * a[m, i]


class InverseJacobian:
    """``H = J₀⁻¹ + Σ_m a_m b_mᵀ``: an LU-factorised Jacobian plus Broyden's corrections.

    Parameters
    ----------
    lu : ndarray, shape (n, n)
        LU factors of ``J₀`` (LAPACK ``getrf`` layout, Fortran order).
    pivots : ndarray, shape (n,)
        Pivot indices of ``getrf``.
    step : float
        The effective step ``β h`` that ``J₀`` was computed for.
    capacity : int
        Most rank-one corrections kept; when full, :attr:`full` becomes True.
    """

    def __init__(self, lu: np.ndarray, pivots: np.ndarray, step: float,
                 capacity: int = 100) -> None:
        self.lu = lu
        self.pivots = pivots
        self.step = float(step)
        n = lu.shape[0]
        self.a = np.empty((capacity, n))
        self.b = np.empty((capacity, n))
        self.count = 0

    @classmethod
    def factorise(cls, jacobian: np.ndarray, step: float, capacity: int = 100) -> InverseJacobian:
        """LU-factorise ``jacobian`` (raises ``numpy.linalg.LinAlgError`` if singular)."""
        lu, piv, info = lapack.dgetrf(np.asfortranarray(jacobian))
        if info != 0:
            raise np.linalg.LinAlgError(f"approximate Jacobian is singular (getrf info {info})")
        return cls(lu, piv, step, capacity)

    @property
    def full(self) -> bool:
        """Whether the correction memory is full."""
        return self.count >= self.a.shape[0]

    def apply(self, v: np.ndarray, out: np.ndarray) -> None:
        """``out = H v`` for ``v`` of shape (n,)."""
        x, info = lapack.dgetrs(self.lu, self.pivots, v)
        out[:] = x
        if self.count:
            _add_memory(self.a, self.b, self.count, v, out)

    def add(self, a: np.ndarray, b: np.ndarray) -> None:
        """Append the correction ``a bᵀ``."""
        self.a[self.count] = a
        self.b[self.count] = b
        self.count += 1

    def arrays(self) -> dict[str, np.ndarray]:
        """Everything needed to rebuild it exactly (for checkpoints)."""
        return {
            "lu": np.ascontiguousarray(self.lu),
            "pivots": np.asarray(self.pivots, dtype=np.int64),
            "corrections_a": self.a[: self.count].copy(),
            "corrections_b": self.b[: self.count].copy(),
        }

    @classmethod
    def from_arrays(cls, arrays: dict[str, np.ndarray], step: float,
                    capacity: int = 100) -> InverseJacobian:
        """Inverse of :meth:`arrays`."""
        inv = cls(np.asfortranarray(arrays["lu"]), np.asarray(arrays["pivots"], dtype=np.int32),
                  step, capacity)
        k = arrays["corrections_a"].shape[0]
        inv.a[:k] = arrays["corrections_a"]
        inv.b[:k] = arrays["corrections_b"]
        inv.count = k
        return inv
