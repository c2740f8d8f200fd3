"""Monodromy matrix and Floquet multipliers of the out-of-plane dynamics of a planar beat.

``ẏ = J(t) y`` (:mod:`flagellum.stability.linear`) is integrated over one period of the
periodic planar beat with the 3-stage Radau IIA collocation method (order 5, L-stable: the
torque balance and the shortest bending modes decay far faster than a beat) at a fixed
number of steps, for all ``2N + 1`` columns at once: ``Φ(t0 + T) = M``, the monodromy
matrix. ``J`` is periodic in the body coordinates used (material rotations and ``z_1``),
so ``y(t0 + kT) = M^k y(t0)``.

The three out-of-plane rigid-body motions (translation along ``e_z``, rotation about the
two in-plane axes) span an invariant subspace of ``M`` (multipliers of modulus one: ``1``
and ``e^{±iΔφ}``, ``Δφ`` the beat's net in-plane turn per period). They are set apart by
writing ``M`` in the basis (rigid modes at ``t0``, orthonormal complement): the
complement block holds the multipliers of the shape, which decide stability.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import lu_factor, lu_solve

from flagellum.blas_threads import one_blas_thread
from flagellum.planar.orbit import PeriodicOrbit
from flagellum.stability.linear import OutOfPlaneOperator, rigid_modes

_S6 = np.sqrt(6.0)
RADAU_C = np.array([(4.0 - _S6) / 10.0, (4.0 + _S6) / 10.0, 1.0])
RADAU_A = np.array([
    [(88.0 - 7.0 * _S6) / 360.0, (296.0 - 169.0 * _S6) / 1800.0, (-2.0 + 3.0 * _S6) / 225.0],
    [(296.0 + 169.0 * _S6) / 1800.0, (88.0 + 7.0 * _S6) / 360.0, (-2.0 - 3.0 * _S6) / 225.0],
    [(16.0 - _S6) / 36.0, (16.0 + _S6) / 36.0, 1.0 / 9.0],
])


@dataclass
class Monodromy:
    """The fundamental matrix of the out-of-plane dynamics over one period.

    Attributes
    ----------
    times : ndarray, shape (K + 1,)
        Step ends ``t0 … t0 + T`` (time).
    fundamental : ndarray, shape (K + 1, 2N + 1, 2N + 1)
        ``Φ(t_k)`` with ``Φ(t0) = I``.
    """

    times: np.ndarray
    fundamental: np.ndarray

    @property
    def matrix(self) -> np.ndarray:
        """``M = Φ(t0 + T)``, shape (2N + 1, 2N + 1)."""
        return self.fundamental[-1]


def monodromy(orbit: PeriodicOrbit, steps: int = 200) -> Monodromy:
    """Integrate ``Φ̇ = J(t) Φ``, ``Φ(t0) = I`` over one period of ``orbit``.

    Parameters
    ----------
    orbit : PeriodicOrbit
        The periodic planar beat.
    steps : int, default 200
        Radau IIA steps per period.

    Returns
    -------
    Monodromy
    """
    if steps < 1:
        raise ValueError(f"steps must be >= 1; got {steps!r}")
    op = OutOfPlaneOperator(orbit.rod)
    size = op.size
    h = orbit.period / steps
    times = orbit.start + h * np.arange(steps + 1)
    phi = np.empty((steps + 1, size, size))
    phi[0] = np.eye(size)
    eye = np.eye(size)
    block = np.empty((3 * size, 3 * size))
    one_blas_thread()  # small matrices: threads only cost
    for k in range(steps):
        _radau_step(op, orbit, times[k], h, phi[k], eye, block, phi[k + 1])
    return Monodromy(times, phi)


def _radau_step(op: OutOfPlaneOperator, orbit: PeriodicOrbit, t: float, h: float,
                start: np.ndarray, eye: np.ndarray, block: np.ndarray, out: np.ndarray) -> None:
    """One Radau IIA step of ``Φ̇ = J Φ`` from ``start`` (at ``t``) into ``out``.

    The stages solve ``Y_i = Φ + h Σ_j a_ij J(t + c_j h) Y_j`` (one ``3(2N+1)`` system for
    all columns); the method is stiffly accurate, so the step's result is the last stage.
    """
    size = eye.shape[0]
    js = [op.matrix(orbit.state(t + c * h)) for c in RADAU_C]
    for i in range(3):
        for j in range(3):
            block[i * size:(i + 1) * size, j * size:(j + 1) * size] = (
                (eye if i == j else 0.0) - h * RADAU_A[i, j] * js[j]
            )
    stages = lu_solve(lu_factor(block), np.tile(start, (3, 1)))
    out[:] = stages[2 * size:]


@dataclass
class FloquetSpectrum:
    """Floquet multipliers of the out-of-plane dynamics, rigid-body modes set apart.

    Attributes
    ----------
    multipliers : ndarray, shape (2N − 2,), complex
        Multipliers of the shape, by decreasing modulus.
    vectors : ndarray, shape (2N + 1, 2N − 2), complex
        Their eigenvectors at ``t0`` in the full coordinates ``(z_1, α, β)`` (each
        defined up to a rigid-body motion; unit 2-norm).
    rigid_multipliers : ndarray, shape (3,), complex
        Multipliers of the three rigid-body motions.
    leakage : float
        ``‖M R − R (R⁺ M R)‖ / ‖M R‖`` for the rigid basis ``R``: how far the rigid subspace
        is from invariant (round-off and the orbit's periodicity error; 0 in exact arithmetic).
    """

    multipliers: np.ndarray
    vectors: np.ndarray
    rigid_multipliers: np.ndarray
    leakage: float

    @property
    def leading(self) -> complex:
        """The multiplier of largest modulus (rigid modes excluded)."""
        return complex(self.multipliers[0])


def floquet_spectrum(orbit: PeriodicOrbit, mono: Monodromy) -> FloquetSpectrum:
    """Split the monodromy into its rigid-body and shape parts and diagonalise both."""
    m = mono.matrix
    rigid = rigid_modes(orbit.state(orbit.start))
    q_r, _ = np.linalg.qr(rigid)
    full, _ = np.linalg.qr(np.concatenate([q_r, np.eye(m.shape[0])], axis=1))
    basis = np.concatenate([q_r, full[:, 3:m.shape[0]]], axis=1)
    # ``full`` starts with the span of q_r; its remaining columns complete an orthonormal basis
    mq = basis.T @ m @ basis
    mr = m @ q_r
    leakage = float(np.linalg.norm(mq[3:, :3]) / max(np.linalg.norm(mr), 1e-300))
    rigid_mult = np.linalg.eigvals(mq[:3, :3])
    vals, vecs = np.linalg.eig(mq[3:, 3:])
    order = np.argsort(-np.abs(vals))
    vals, vecs = vals[order], vecs[:, order]
    shape_vectors = basis[:, 3:] @ vecs
    shape_vectors /= np.linalg.norm(shape_vectors, axis=0)
    return FloquetSpectrum(vals, shape_vectors, rigid_mult[np.argsort(-np.abs(rigid_mult))],
                           leakage)
