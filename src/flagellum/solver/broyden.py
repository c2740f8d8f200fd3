"""Bad (second) Broyden iteration on an explicitly stored approximate inverse Jacobian.

Starting from ``H₀ ≈ J⁻¹``, each iteration takes ``ΔX = −H f(X)`` and updates the
inverse directly,

    H ← H + (ΔX − H Δf) Δfᵀ / (Δfᵀ Δf),

which is the update of thesis eqs. (3.41)–(3.42) (Schoeller et al. 2021) written
with the inverse kept dense. The iteration stops when every residual component is
below the tolerance in absolute value (the reference's acceptance test): where
it stops depends only on that test, not on ``H₀``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np


@dataclass
class BroydenResult:
    """Outcome of one Broyden solve.

    Attributes
    ----------
    solution : ndarray, shape (n,)
        Last iterate (the converged solution when ``converged``).
    residual : ndarray, shape (n,)
        Residual at ``solution``.
    iterations : int
        Residual evaluations after the initial one (each is one iteration).
    converged : bool
        Whether ``max|f| < tolerance`` was reached.
    reason : str
        Why it stopped, in words.
    """

    solution: np.ndarray
    residual: np.ndarray
    iterations: int
    converged: bool
    reason: str


def bad_broyden(
    residual: Callable[[np.ndarray], np.ndarray],
    guess: np.ndarray,
    inverse_jacobian: np.ndarray,
    tolerance: float,
    max_iterations: int,
) -> BroydenResult:
    """Solve ``f(X) = 0`` by the bad Broyden method.

    Parameters
    ----------
    residual : callable
        ``f``: (n,) → (n,). May reuse an internal output buffer; its result is copied.
    guess : ndarray, shape (n,)
        Starting point.
    inverse_jacobian : ndarray, shape (n, n)
        Approximate ``J⁻¹`` at the start; not modified.
    tolerance : float
        Accept when ``max_i |f_i| < tolerance``.
    max_iterations : int
        Budget of iterations.

    Returns
    -------
    BroydenResult
    """
    x = np.array(guess, dtype=float)
    f = np.array(residual(x))
    if not np.all(np.isfinite(f)):
        return BroydenResult(x, f, 0, False, "non-finite residual at the initial guess")
    if np.max(np.abs(f)) < tolerance:
        return BroydenResult(x, f, 0, True, "converged")
    limit = 1e8 * max(float(np.max(np.abs(f))), 1.0)
    h = np.array(inverse_jacobian, dtype=float, order="C")
    dx = np.empty_like(x)
    hdf = np.empty_like(x)
    for it in range(1, max_iterations + 1):
        np.dot(h, f, out=dx)
        dx *= -1.0
        x += dx
        f_new = np.array(residual(x))
        if not np.all(np.isfinite(f_new)):
            return BroydenResult(x, f_new, it, False, "non-finite residual")
        if np.max(np.abs(f_new)) > limit:
            return BroydenResult(x, f_new, it, False, "diverged")
        if np.max(np.abs(f_new)) < tolerance:
            return BroydenResult(x, f_new, it, True, "converged")
        df = f_new - f
        denom = float(df @ df)
        if denom == 0.0:
            return BroydenResult(x, f_new, it, False, "stagnated (residual did not change)")
        np.dot(h, df, out=hdf)
        hdf -= dx
        # H -= (H Δf − ΔX) Δfᵀ / |Δf|²
        h -= np.outer(hdf, df / denom)
        f = f_new
    return BroydenResult(
        x, f, max_iterations, False,
        f"no convergence in {max_iterations} iterations (max |f| = {np.max(np.abs(f)):.3e})",
    )
