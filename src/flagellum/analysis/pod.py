"""Proper orthogonal decomposition (POD) of a space-time field (thesis section 3.4).

``field(s, t) = mean(s) + sum_i B_i(t) mode_i(s)``: the mean is the time average,
the spatial modes are the eigenvectors of the covariance
``C = X^T X / (M - 1)`` of the mean-removed field X (rows = time points), ordered
by eigenvalue, and the coefficients are ``B = X Phi``. Computed by a thin SVD of
X, which is equivalent and better conditioned. Samples are assumed evenly spaced
in s (``geometry.fit_centreline`` guarantees this).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["POD", "pod", "reconstruct"]


@dataclass
class POD:
    """Result of :func:`pod`.

    Attributes
    ----------
    mean : ndarray, shape (N,)
        Time-averaged field (the "mean shape").
    modes : ndarray, shape (K, N)
        Orthonormal spatial modes, largest variance first. Each mode's sign is
        fixed so that its largest-magnitude entry is positive.
    coefficients : ndarray, shape (T, K)
        Time coefficients B_i(t).
    eigenvalues : ndarray, shape (K,)
        Variance captured by each mode (covariance eigenvalues).
    variance_fraction : ndarray, shape (K,)
        Fraction of the total variance captured by each mode.
    """

    mean: np.ndarray
    modes: np.ndarray
    coefficients: np.ndarray
    eigenvalues: np.ndarray
    variance_fraction: np.ndarray

    @property
    def cumulative(self) -> np.ndarray:
        """Cumulative variance fraction, shape (K,)."""
        return np.cumsum(self.variance_fraction)

    @property
    def total_variance(self) -> float:
        """Sum of all covariance eigenvalues (including modes not kept)."""
        frac = self.variance_fraction[0] if self.variance_fraction.size else 0.0
        return float(self.eigenvalues[0] / frac) if frac > 0 else 0.0

    def phase(self) -> np.ndarray:
        """Unwrapped phase ``atan2(B2, B1)`` along the B1-B2 limit cycle, shape (T,)."""
        if self.coefficients.shape[1] < 2:
            return np.zeros(self.coefficients.shape[0])
        return np.unwrap(np.arctan2(self.coefficients[:, 1], self.coefficients[:, 0]))


def pod(field: np.ndarray, n_modes: int | None = None) -> POD:
    """Proper orthogonal decomposition of a (time, space) field.

    Parameters
    ----------
    field : ndarray, shape (T, N)
        E.g. signed curvature kappa(s, t) (rows are frames).
    n_modes : int, optional
        Number of modes kept (default: all, ``min(T, N)``).

    Returns
    -------
    POD
    """
    x = np.asarray(field, dtype=float)
    if x.ndim != 2 or x.shape[0] < 2:
        raise ValueError("pod needs a (time, space) array with at least two frames.")
    mean = x.mean(axis=0)
    xc = x - mean
    u, sv, vt = np.linalg.svd(xc, full_matrices=False)
    eig = sv**2 / (x.shape[0] - 1)
    total = eig.sum()
    frac = eig / total if total > 0 else np.zeros_like(eig)
    k = eig.size if n_modes is None else min(int(n_modes), eig.size)
    modes = vt[:k].copy()
    coeff = u[:, :k] * sv[:k]
    signs = np.sign(modes[np.arange(k), np.argmax(np.abs(modes), axis=1)])
    signs[signs == 0] = 1.0
    modes *= signs[:, None]
    coeff *= signs[None, :]
    return POD(mean, modes, coeff, eig[:k], frac[:k])


def reconstruct(result: POD, n_modes: int | None = None) -> np.ndarray:
    """Field rebuilt from the mean and the first ``n_modes`` modes, shape (T, N)."""
    k = result.modes.shape[0] if n_modes is None else int(n_modes)
    return result.mean + result.coefficients[:, :k] @ result.modes[:k]
