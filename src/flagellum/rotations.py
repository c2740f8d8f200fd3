"""Unit quaternions and their Lie algebra, as numba kernels on arrays.

Conventions (thesis appendix 10.2): a quaternion is stored scalar first,
``q = (w, x, y, z)``; the product is ``pq = (p0 q0 - p·q, p0 q + q0 p + p × q)``;
the rotation matrix ``R(q)`` of eq. (10.13) maps the lab axes to the material
frame, so that ``d1, d2, d3`` are the columns of ``R(q)``. A Lie-algebra element
``u`` (a 3-vector, radians) maps to ``exp(u) = (cos(|u|/2), sin(|u|/2) u/|u|)``,
the rotation by ``|u|`` about ``u/|u|``, and orientations are updated by left
multiplication, ``q(t + Δt) = exp(u) q(t)``, so that ``u ≈ ω Δt`` for a lab-frame
angular velocity ``ω``.
"""

from __future__ import annotations

import math

import numba
import numpy as np

_SMALL = 1e-6


@numba.njit(cache=True, inline="always")
def quat_mul(p: np.ndarray, q: np.ndarray, out: np.ndarray) -> None:
    """Quaternion product ``out = p q`` (all shape (4,), scalar first)."""
    p0, p1, p2, p3 = p[0], p[1], p[2], p[3]
    q0, q1, q2, q3 = q[0], q[1], q[2], q[3]
    out[0] = p0 * q0 - p1 * q1 - p2 * q2 - p3 * q3
    out[1] = p0 * q1 + q0 * p1 + p2 * q3 - p3 * q2
    out[2] = p0 * q2 + q0 * p2 + p3 * q1 - p1 * q3
    out[3] = p0 * q3 + q0 * p3 + p1 * q2 - p2 * q1


@numba.njit(cache=True, inline="always")
def exp_map(u: np.ndarray, out: np.ndarray) -> None:
    """Exponential map of a Lie-algebra element ``u`` (3,) to a unit quaternion ``out`` (4,)."""
    theta = math.sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2])
    half = 0.5 * theta
    if theta < _SMALL:
        # sin(θ/2)/θ = 1/2 - θ²/48 + O(θ⁴)
        s = 0.5 - theta * theta / 48.0
        c = 1.0 - half * half / 2.0 + half**4 / 24.0
    else:
        s = math.sin(half) / theta
        c = math.cos(half)
    out[0] = c
    out[1] = s * u[0]
    out[2] = s * u[1]
    out[3] = s * u[2]


@numba.njit(cache=True, inline="always")
def dexp_inv_coefficient(u: np.ndarray) -> float:
    """The bracket ``(|u| cot(|u|/2) - 2) / (2|u|²)`` of :func:`dexp_inv` for ``u`` (3,).

    With the series ``-1/12 - |u|²/720`` for small ``|u|``. A caller that applies
    ``dexp⁻¹_u`` to many vectors for the same ``u`` computes it once
    (:func:`dexp_inv_with`).
    """
    t2 = u[0] * u[0] + u[1] * u[1] + u[2] * u[2]
    theta = math.sqrt(t2)
    if theta < 1e-4:
        return -1.0 / 12.0 - t2 / 720.0
    return (theta / math.tan(0.5 * theta) - 2.0) / (2.0 * t2)


@numba.njit(cache=True, inline="always")
def dexp_inv_with(u: np.ndarray, coef: float, w: np.ndarray, out: np.ndarray) -> None:
    """``out = dexp⁻¹_u(w)`` given ``coef = dexp_inv_coefficient(u)`` (bitwise :func:`dexp_inv`)."""
    c0 = u[1] * w[2] - u[2] * w[1]
    c1 = u[2] * w[0] - u[0] * w[2]
    c2 = u[0] * w[1] - u[1] * w[0]
    cc0 = u[1] * c2 - u[2] * c1
    cc1 = u[2] * c0 - u[0] * c2
    cc2 = u[0] * c1 - u[1] * c0
    out[0] = w[0] - 0.5 * c0 - coef * cc0
    out[1] = w[1] - 0.5 * c1 - coef * cc1
    out[2] = w[2] - 0.5 * c2 - coef * cc2


@numba.njit(cache=True, inline="always")
def dexp_inv(u: np.ndarray, w: np.ndarray, out: np.ndarray) -> None:
    """Inverse differential of the exponential map, ``out = dexp⁻¹_u(w)`` (all shape (3,)).

    ``dexp⁻¹_u(w) = w - ½ u × w - [(|u| cot(|u|/2) - 2) / (2|u|²)] u × (u × w)``
    (thesis eq. after 3.33), with the series ``-1/12 - |u|²/720`` of the bracket
    for small ``|u|``.
    """
    dexp_inv_with(u, dexp_inv_coefficient(u), w, out)


@numba.njit(cache=True, inline="always")
def rotation_matrix(q: np.ndarray, out: np.ndarray) -> None:
    """Rotation matrix ``R(q)`` (3, 3) of a unit quaternion (eq. 10.13); columns are d1, d2, d3."""
    q0, q1, q2, q3 = q[0], q[1], q[2], q[3]
    out[0, 0] = 2.0 * q0 * q0 - 1.0 + 2.0 * q1 * q1
    out[0, 1] = 2.0 * q1 * q2 - 2.0 * q0 * q3
    out[0, 2] = 2.0 * q1 * q3 + 2.0 * q0 * q2
    out[1, 0] = 2.0 * q1 * q2 + 2.0 * q0 * q3
    out[1, 1] = 2.0 * q0 * q0 - 1.0 + 2.0 * q2 * q2
    out[1, 2] = 2.0 * q2 * q3 - 2.0 * q0 * q1
    out[2, 0] = 2.0 * q1 * q3 - 2.0 * q0 * q2
    out[2, 1] = 2.0 * q2 * q3 + 2.0 * q0 * q1
    out[2, 2] = 2.0 * q0 * q0 - 1.0 + 2.0 * q3 * q3


@numba.njit(cache=True)
def frames(quaternions: np.ndarray) -> np.ndarray:
    """Material frames of many orientations.

    Parameters
    ----------
    quaternions : ndarray, shape (N, 4)
        Unit quaternions, scalar first.

    Returns
    -------
    ndarray, shape (N, 3, 3)
        ``R(q_n)``; ``[n, :, j]`` is the material vector ``d_{j+1}`` of segment ``n``.
    """
    n = quaternions.shape[0]
    out = np.empty((n, 3, 3))
    for i in range(n):
        rotation_matrix(quaternions[i], out[i])
    return out


@numba.njit(cache=True)
def exp_map_many(u: np.ndarray) -> np.ndarray:
    """Exponential map of many Lie-algebra elements ``u`` (N, 3) → unit quaternions (N, 4)."""
    n = u.shape[0]
    out = np.empty((n, 4))
    for i in range(n):
        exp_map(u[i], out[i])
    return out


@numba.njit(cache=True)
def quat_mul_many(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Row-wise quaternion products ``p_n q_n`` of (N, 4) arrays → (N, 4)."""
    n = p.shape[0]
    out = np.empty((n, 4))
    for i in range(n):
        quat_mul(p[i], q[i], out[i])
    return out


@numba.njit(cache=True, inline="always")
def log_map(q: np.ndarray, out: np.ndarray) -> None:
    """Logarithm of a unit quaternion ``q`` (4,) to a Lie-algebra element ``out`` (3,).

    The inverse of :func:`exp_map` on rotations by at most π: ``q`` and ``−q`` give the
    same element (the sign with a non-negative scalar part is taken).
    """
    w, x, y, z = q[0], q[1], q[2], q[3]
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    s = math.sqrt(x * x + y * y + z * z)
    if s < _SMALL:
        # θ / sin(θ/2) = 2 / w (1 + s²/(6 w²)) + O(s⁴) with θ = 2 atan2(s, w)
        f = 2.0 / w * (1.0 + s * s / (6.0 * w * w))
    else:
        f = 2.0 * math.atan2(s, w) / s
    out[0] = f * x
    out[1] = f * y
    out[2] = f * z


# ------------------------------------------------------------------ numpy forms on arrays
# The kernels above are for compiled code; these take and return whole arrays (any
# leading shape) for the rest of the package. The two products round differently
# (``p0 q0 - (p1 q1 + p2 q2 + p3 q3)`` here), so each caller keeps the one it has.


def quaternion_product(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Quaternion products ``p q`` of arrays of shape (..., 4) (scalar first) → (..., 4)."""
    p0, pv = p[..., :1], p[..., 1:]
    q0, qv = q[..., :1], q[..., 1:]
    return np.concatenate(
        [p0 * q0 - np.sum(pv * qv, axis=-1, keepdims=True),
         p0 * qv + q0 * pv + np.cross(pv, qv)], axis=-1)


def quaternion_to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrices R(q) of unit quaternions (thesis eq. 10.13).

    Parameters
    ----------
    q : ndarray, shape (..., 4)
        Quaternions (w, x, y, z), scalar first; normalised here.

    Returns
    -------
    ndarray, shape (..., 3, 3)
        R(q); its columns are the material vectors d1, d2, d3.
    """
    q = np.asarray(q, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = np.moveaxis(q, -1, 0)
    r = np.empty(q.shape[:-1] + (3, 3))
    r[..., 0, 0] = 2 * w * w - 1 + 2 * x * x
    r[..., 0, 1] = 2 * x * y - 2 * w * z
    r[..., 0, 2] = 2 * x * z + 2 * w * y
    r[..., 1, 0] = 2 * x * y + 2 * w * z
    r[..., 1, 1] = 2 * w * w - 1 + 2 * y * y
    r[..., 1, 2] = 2 * y * z - 2 * w * x
    r[..., 2, 0] = 2 * x * z - 2 * w * y
    r[..., 2, 1] = 2 * y * z + 2 * w * x
    r[..., 2, 2] = 2 * w * w - 1 + 2 * z * z
    return r


def matrix_to_quaternion(r: np.ndarray) -> np.ndarray:
    """Unit quaternions (w, x, y, z) with ``w >= 0`` of rotation matrices.

    Parameters
    ----------
    r : ndarray, shape (..., 3, 3)
        Rotation matrices.

    Returns
    -------
    ndarray, shape (..., 4)
    """
    r = np.asarray(r, dtype=float)
    m = r.reshape(-1, 3, 3)
    # Bar-Itzhack: the quaternion is the leading eigenvector of a symmetric 4x4 matrix
    k = np.empty((m.shape[0], 4, 4))
    k[:, 0, 0] = m[:, 0, 0] + m[:, 1, 1] + m[:, 2, 2]
    k[:, 1, 1] = m[:, 0, 0] - m[:, 1, 1] - m[:, 2, 2]
    k[:, 2, 2] = -m[:, 0, 0] + m[:, 1, 1] - m[:, 2, 2]
    k[:, 3, 3] = -m[:, 0, 0] - m[:, 1, 1] + m[:, 2, 2]
    k[:, 0, 1] = k[:, 1, 0] = m[:, 2, 1] - m[:, 1, 2]
    k[:, 0, 2] = k[:, 2, 0] = m[:, 0, 2] - m[:, 2, 0]
    k[:, 0, 3] = k[:, 3, 0] = m[:, 1, 0] - m[:, 0, 1]
    k[:, 1, 2] = k[:, 2, 1] = m[:, 1, 0] + m[:, 0, 1]
    k[:, 1, 3] = k[:, 3, 1] = m[:, 0, 2] + m[:, 2, 0]
    k[:, 2, 3] = k[:, 3, 2] = m[:, 2, 1] + m[:, 1, 2]
    _, vec = np.linalg.eigh(k / 3.0)
    q = vec[:, :, -1]
    q = q * np.where(q[:, :1] < 0, -1.0, 1.0)
    return q.reshape(r.shape[:-2] + (4,))
