"""RPY velocities without the matrix: ``(v, ω) = M (F, T)`` pair by pair.

A Broyden iteration needs the velocities of one force-torque vector, not the mobility
matrix: assembling the (6N, 6N) matrix writes 36 numbers a pair twice and the product
reads them again. Here each pair's blocks are formed in registers (the same coefficients
as :func:`flagellum.hydro.rpy.fill_free_space` and :func:`~flagellum.hydro.rpy.fill_wall_space`:
:func:`~flagellum.hydro.rpy._pair_coefficients`, :func:`~flagellum.hydro.wall.image_pair`,
:func:`~flagellum.hydro.wall.wall_self_coefficients`) and applied to both segments of the
pair at once. The result equals the dense product to rounding (the sums run in another
order); the matrix itself is still built where it is needed (the approximate Jacobian).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from flagellum.hydro.rpy import _pair_coefficients
from flagellum.hydro.wall import image_pair, wall_self_coefficients

__all__ = ["apply_mobility"]


@numba.njit(cache=True, inline="always")
def _add(v, row, m, scale, x0, x1, x2):
    """``v[row:row+3] += scale (m x)`` for a row-major 3x3 tuple ``m``."""
    v[row] += scale * (m[0] * x0 + m[1] * x1 + m[2] * x2)
    v[row + 1] += scale * (m[3] * x0 + m[4] * x1 + m[5] * x2)
    v[row + 2] += scale * (m[6] * x0 + m[7] * x1 + m[8] * x2)


@numba.njit(cache=True, inline="always")
def _add_t(v, row, m, scale, x0, x1, x2):
    """``v[row:row+3] += scale (mᵀ x)`` for a row-major 3x3 tuple ``m``."""
    v[row] += scale * (m[0] * x0 + m[3] * x1 + m[6] * x2)
    v[row + 1] += scale * (m[1] * x0 + m[4] * x1 + m[7] * x2)
    v[row + 2] += scale * (m[2] * x0 + m[5] * x1 + m[8] * x2)


@numba.njit(cache=True)
def apply_mobility(positions: np.ndarray, a: float, mu: float, wall: bool, authors: bool,
                   force_torque: np.ndarray, out: np.ndarray) -> int:
    """Velocities ``out = M(positions) force_torque`` of the RPY mobility, matrix-free.

    The mobility is that of :func:`flagellum.hydro.rpy.fill_free_space` (``wall`` False)
    or :func:`~flagellum.hydro.rpy.fill_wall_space`, for validated inputs (no checks).

    Parameters
    ----------
    positions : numpy.ndarray, shape (N, 3), float64
        Sphere centres (length); ``z >= a`` with a wall.
    a : float
        Sphere radius (length).
    mu : float
        Viscosity (force · time / length²).
    wall : bool
        Add the image terms of a no-slip wall at ``z = 0``.
    authors : bool
        The authors' far-field form, coupling signs and factors; ``False``: the correct
        tensors.
    force_torque : numpy.ndarray, shape (6N,), float64
        Particle-major ``(F_1, T_1, F_2, T_2, ...)`` (force, force · length).
    out : numpy.ndarray, shape (6N,), float64
        Overwritten with ``(v_1, ω_1, v_2, ω_2, ...)`` (length/time, 1/time).

    Returns
    -------
    int
        As the fills: ``i * N + j`` of the first coincident pair with the authors' tensors
        (``out`` is then not meaningful), else -1.
    """
    n = positions.shape[0]
    pi = math.pi
    st = 1.0 / (6.0 * pi * mu * a)
    sr = 1.0 / (8.0 * pi * mu * a**3)
    ft = force_torque
    for i in range(n):
        b = 6 * i
        for k in range(3):
            out[b + k] = st * ft[b + k]
            out[b + 3 + k] = sr * ft[b + 3 + k]
        if wall:
            par, perp, rot, w_f, v_t = wall_self_coefficients(positions[i, 2], a, mu, authors)
            out[b] += par * ft[b] - v_t * ft[b + 4]
            out[b + 1] += par * ft[b + 1] + v_t * ft[b + 3]
            out[b + 2] += perp * ft[b + 2]
            out[b + 3] += -5.0 * rot * ft[b + 3] - w_f * ft[b + 1]
            out[b + 4] += -5.0 * rot * ft[b + 4] + w_f * ft[b]
            out[b + 5] += -2.0 * rot * ft[b + 5]
    singular = -1
    a2 = a * a
    f_t = 1.0 / (6.0 * pi * mu)
    f_r = 1.0 / (16.0 * pi * mu)
    f_c = 1.0 / (8.0 * pi * mu)
    s_rt = -1.0
    s_tr = -3.0 / (4.0 * a * a)
    for i in range(n):
        xi = positions[i, 0]
        yi = positions[i, 1]
        zi = positions[i, 2]
        bi = 6 * i
        fi0 = ft[bi]
        fi1 = ft[bi + 1]
        fi2 = ft[bi + 2]
        ti0 = ft[bi + 3]
        ti1 = ft[bi + 4]
        ti2 = ft[bi + 5]
        for j in range(i + 1, n):
            bj = 6 * j
            e0 = xi - positions[j, 0]
            e1 = yi - positions[j, 1]
            e2 = zi - positions[j, 2]
            r2 = e0 * e0 + e1 * e1 + e2 * e2
            r = math.sqrt(r2)
            if r > 0.0:
                e0 /= r
                e1 /= r
                e2 /= r
            else:
                e0 = 0.0
                e1 = 0.0
                e2 = 0.0
                if authors:
                    if singular < 0:
                        singular = i * n + j
                    continue
            c_i, c_ee, d_i, d_ee, g = _pair_coefficients(r, r2, a, mu, authors, st, sr)
            gt = -g if authors else g
            fj0 = ft[bj]
            fj1 = ft[bj + 1]
            fj2 = ft[bj + 2]
            tj0 = ft[bj + 3]
            tj1 = ft[bj + 4]
            tj2 = ft[bj + 5]
            # free space: M^tt = c_i I + c_ee e e, M^rr = d_i I + d_ee e e, M^rt = g [e]x,
            # M^tr = gt [e]x; the reversed pair has e -> -e
            ef = c_ee * (e0 * fj0 + e1 * fj1 + e2 * fj2)
            et = d_ee * (e0 * tj0 + e1 * tj1 + e2 * tj2)
            efi = c_ee * (e0 * fi0 + e1 * fi1 + e2 * fi2)
            eti = d_ee * (e0 * ti0 + e1 * ti1 + e2 * ti2)
            out[bi] += c_i * fj0 + ef * e0 + gt * (e1 * tj2 - e2 * tj1)
            out[bi + 1] += c_i * fj1 + ef * e1 + gt * (e2 * tj0 - e0 * tj2)
            out[bi + 2] += c_i * fj2 + ef * e2 + gt * (e0 * tj1 - e1 * tj0)
            out[bi + 3] += d_i * tj0 + et * e0 + g * (e1 * fj2 - e2 * fj1)
            out[bi + 4] += d_i * tj1 + et * e1 + g * (e2 * fj0 - e0 * fj2)
            out[bi + 5] += d_i * tj2 + et * e2 + g * (e0 * fj1 - e1 * fj0)
            out[bj] += c_i * fi0 + efi * e0 - gt * (e1 * ti2 - e2 * ti1)
            out[bj + 1] += c_i * fi1 + efi * e1 - gt * (e2 * ti0 - e0 * ti2)
            out[bj + 2] += c_i * fi2 + efi * e2 - gt * (e0 * ti1 - e1 * ti0)
            out[bj + 3] += d_i * ti0 + eti * e0 - g * (e1 * fi2 - e2 * fi1)
            out[bj + 4] += d_i * ti1 + eti * e1 - g * (e2 * fi0 - e0 * fi2)
            out[bj + 5] += d_i * ti2 + eti * e2 - g * (e0 * fi1 - e1 * fi0)
            if not wall:
                continue
            # the image blocks of fill_wall_space, applied instead of written
            tt, rr, k_ij, k_ji = image_pair(xi, yi, zi, positions[j, 0], positions[j, 1],
                                            positions[j, 2], a2, f_t, f_r, f_c)
            _add(out, bi, tt, 1.0, fj0, fj1, fj2)
            _add(out, bi + 3, rr, 1.0, tj0, tj1, tj2)
            _add_t(out, bj, tt, 1.0, fi0, fi1, fi2)
            _add_t(out, bj + 3, rr, 1.0, ti0, ti1, ti2)
            if authors:
                _add_t(out, bi, k_ij, s_tr, tj0, tj1, tj2)
                _add(out, bi + 3, k_ij, s_rt, fj0, fj1, fj2)
                _add_t(out, bj, k_ji, s_tr, ti0, ti1, ti2)
                _add(out, bj + 3, k_ji, s_rt, fi0, fi1, fi2)
            else:
                _add_t(out, bi, k_ji, 1.0, tj0, tj1, tj2)
                _add(out, bi + 3, k_ij, 1.0, fj0, fj1, fj2)
                _add_t(out, bj, k_ij, 1.0, ti0, ti1, ti2)
                _add(out, bj + 3, k_ji, 1.0, fi0, fi1, fi2)
    return singular
