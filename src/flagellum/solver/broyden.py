"""Bad (second) Broyden iteration on an explicitly stored approximate inverse Jacobian.

Starting from ``H ≈ J⁻¹``, each iteration takes ``ΔX = −H f(X)`` and updates the
inverse directly,

    H ← H + (ΔX − H Δf) Δfᵀ / (Δfᵀ Δf),

which is the update of thesis eqs. (3.41)–(3.42) (Schoeller et al. 2021) written
with the inverse kept dense and updated in place. The iteration stops when every
residual component is below the tolerance in absolute value (the reference's
acceptance test): where it stops depends only on that test, not on ``H``. The
updated ``H`` is a good start for the next, similar, system, so the caller may
carry it from step to step.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numba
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


@numba.njit(cache=True)
def _max_abs(f: np.ndarray) -> float:
    m = 0.0
    for i in range(f.shape[0]):
        a = abs(f[i])
        if not a <= m:  # also catches NaN
            m = a
    return m


def bad_broyden(
    residual: Callable[..., np.ndarray],
    guess: np.ndarray,
    inverse_jacobian,
    tolerance: float,
    max_iterations: int,
) -> BroydenResult:
    """Solve ``f(X) = 0`` by the bad Broyden method.

    Parameters
    ----------
    residual : callable
        ``f(x, out=None)``: (n,) → (n,), writing into ``out`` when given.
    guess : ndarray, shape (n,)
        Starting point (not modified).
    inverse_jacobian : InverseJacobian
        Approximate ``J⁻¹`` (anything with ``apply(v, out)``, ``add(a, b)`` and ``full``);
        **updated in place** with the iteration's rank-one corrections.
    tolerance : float
        Accept when ``max_i |f_i| < tolerance``.
    max_iterations : int
        Budget of iterations.

    Returns
    -------
    BroydenResult

    Notes
    -----
    One application of ``H`` per iteration: with ``g = H f_new`` (before the
    update) and ``ΔX = −H f``, ``H Δf = g + ΔX``, so the correction is
    ``a = −g / |Δf|²`` along ``b = Δf`` and the next step is ``−(g + a (Δf·f_new))``.
    """
    h = inverse_jacobian
    x = np.array(guess, dtype=float)
    f = np.empty_like(x)
    f_new = np.empty_like(x)
    residual(x, out=f)
    fmax = _max_abs(f)
    if not np.isfinite(fmax):
        return BroydenResult(x, f, 0, False, "non-finite residual at the initial guess")
    if fmax < tolerance:
        return BroydenResult(x, f, 0, True, "converged")
    limit = 1e8 * max(fmax, 1.0)
    dx = np.empty_like(x)
    g = np.empty_like(x)
    df = np.empty_like(x)
    h.apply(f, g)
    np.negative(g, out=dx)
    for it in range(1, max_iterations + 1):
        x += dx
        residual(x, out=f_new)
        fmax = _max_abs(f_new)
        if not np.isfinite(fmax):
            return BroydenResult(x, f_new, it, False, "non-finite residual")
        if fmax < tolerance:
            return BroydenResult(x, f_new, it, True, "converged")
        if fmax > limit:
            return BroydenResult(x, f_new, it, False, "diverged")
        np.subtract(f_new, f, out=df)
        denom = float(df @ df)
        if denom == 0.0:
            return BroydenResult(x, f_new, it, False, "stagnated (residual did not change)")
        h.apply(f_new, g)
        if h.full:
            np.negative(g, out=dx)
        else:
            a = g * (-1.0 / denom)
            h.add(a, df)
            np.multiply(a, float(df @ f_new), out=dx)
            dx += g
            dx *= -1.0
        f, f_new = f_new, f
    return BroydenResult(
        x, f, max_iterations, False,
        f"no convergence in {max_iterations} iterations (max |f| = {_max_abs(f):.3e})",
    )
