"""The published solver's approximate Jacobian, exactly as its code builds it.

A transcription of ``approximate_jacobian.m`` and the blocks it assembles
(``J_block_C``, ``J_block_D``, ``J_block_E``, ``J_block_F``) of the authors'
public MATLAB code (``shibani-veeraragavan/Virtual-Flagellum``), written
0-indexed for the unknowns ``X = (r₁, u₁ … u_N, λ₁ … λ_{N-1})`` and the
residual rows of :class:`flagellum.solver.residual.StepResidual` (positions of
all segments, then orientation increments). It is an approximation built from
the isolated-sphere drag ``1/(6πμa)``, ``1/(8πμa³)`` with the BDF2 factor
``2Δt/3`` at every step (also the first, backward-Euler one), and it keeps the
published code's particularities, which change how the iteration converges and
hence, at a loose tolerance, where each step stops:

* rows ``3 … 3N-1`` are not ``∂f/∂X`` of the position residuals but of
  ``−3/(2Δt)`` times the residual of segment ``m`` minus that of segment 1
  (``J_block_C`` with the factor ``−0.75 ΔL/Δt``, ``J_block_D`` without a time
  factor), while the residual passed to the solver is unchanged;
* ``∂/∂u`` of the orientation rows (``J_block_E``) uses the active moments in
  place of the intrinsic strain, the right-hand joint's active moments for the
  left-hand joint of interior segments, and the left-hand joint's ``β`` term in
  the right-hand off-diagonal block;
* ``dexp⁻¹`` is linearised by its series ``I − ½[u×] + [u×]²/12``.
"""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(cache=True, inline="always")
def _rc(x: np.ndarray) -> np.ndarray:
    """The published ``rcross(x)``: the matrix ``A`` with ``A v = v × x`` (3, 3)."""
    a = np.zeros((3, 3))
    a[0, 1] = x[2]
    a[0, 2] = -x[1]
    a[1, 0] = -x[2]
    a[1, 2] = x[0]
    a[2, 0] = x[1]
    a[2, 1] = -x[0]
    return a


@numba.njit(cache=True, inline="always")
def _outer(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    out = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            out[i, j] = a[i] * b[j]
    return out


@numba.njit(cache=True, inline="always")
def _diagonal_block(dt_du: np.ndarray, u: np.ndarray, omega: np.ndarray,
                    factor: float) -> np.ndarray:
    """``−(2Δt/3)(dT − ½(Ω + U dT) + ([u×ω] + U Ω + U² dT)/12)`` of ``J_block_E``."""
    lie = _rc(u).T
    om = _rc(omega)
    uxw = np.cross(u, omega)
    lie_dt = lie @ dt_du
    return factor * (dt_du - 0.5 * (om + lie_dt)
                     + (_rc(uxw) + lie @ om + lie @ lie_dt) / 12.0)


@numba.njit(cache=True, inline="always")
def _off_block(dt_du: np.ndarray, u: np.ndarray, factor: float) -> np.ndarray:
    """``−(2Δt/3)(dT − ½ U dT + U² dT/12)`` of ``J_block_E``."""
    lie = _rc(u).T
    lie_dt = lie @ dt_du
    return factor * (dt_du - 0.5 * lie_dt + lie @ lie_dt / 12.0)


@numba.njit(cache=True)
def _assemble(frames: np.ndarray, unknowns: np.ndarray, omega: np.ndarray,
              active: np.ndarray, dt: float, viscosity: float, radius: float,
              spacing: float, kb: float, kt: float, jac: np.ndarray) -> None:
    n = frames.shape[0]
    size = 6 * n
    for i in range(size):
        for j in range(size):
            jac[i, j] = 0.0
    d1 = np.empty((n, 3))
    d2 = np.empty((n, 3))
    d3 = np.empty((n, 3))
    for i in range(n):
        for q in range(3):
            d1[i, q] = frames[i, q, 0]
            d2[i, q] = frames[i, q, 1]
            d3[i, q] = frames[i, q, 2]
    u = unknowns[3:3 + 3 * n].copy().reshape(n, 3)
    lam = unknowns[3 + 3 * n:].copy().reshape(n - 1, 3)
    dl = spacing
    ft = 1.0 / (6.0 * math.pi * viscosity * radius)
    tfac = 1.0 / (8.0 * math.pi * viscosity * radius**3)
    lo = 3 + 3 * n  # first λ column
    # rows 0-2: position of the first segment
    fac = dt / (9.0 * math.pi * viscosity * radius)
    for k in range(3):
        jac[k, k] = 1.0
        jac[k, lo + k] = fac
    # J_block_C: rows 3 … 3N-1 (segments 1 … N-1), columns of u; cumulative robot arm
    cfac = -0.75 * dl / dt
    for b in range(n - 1):
        for c in range(b + 2):
            w = 1.0 if (c == 0 or c == b + 1) else 2.0
            blk = (w * cfac) * _rc(d1[c])
            for p in range(3):
                for q in range(3):
                    jac[3 + 3 * b + p, 3 + 3 * c + q] = blk[p, q]
    # J_block_D: rows 3 … 3N-1, columns of λ
    for b in range(n - 1):
        r = 3 + 3 * b
        for k in range(3):
            jac[r + k, lo + k] = ft
        if b + 1 < n - 1:
            for k in range(3):
                jac[r + k, lo + 3 * (b + 1) + k] = -ft
        for k in range(3):
            jac[r + k, lo + 3 * b + k] += ft
    # J_block_E: rows 3N … 6N-1, columns of u
    ro = 3 * n
    efac = -2.0 * dt / 3.0
    for i in range(n):
        lsum = np.zeros(3)
        if i > 0:
            lsum += lam[i - 1]
        if i < n - 1:
            lsum += lam[i]
        cp = -0.5 * dl * (_rc(lsum) @ _rc(d1[i]))
        if i == 0:
            st = active[0]
            m, m1 = 0, 1
            beta = -st[2] + 0.5 * (d2[m1] @ d3[m] - d2[m] @ d3[m1]) / dl
            vec = np.cross(d3[m], d2[m1]) - np.cross(d2[m], d3[m1])
            ep = 0.5 * _outer(d1[m] + d1[m1], vec) / dl
            ep = 0.5 * kt * (beta * _rc(d1[m]) + ep)
            ep = ep + kb * (_rc(d1[m1]) @ _rc(d1[m]) / dl - 0.5 * st[0] * _rc(d2[m])
                            - 0.5 * st[1] * _rc(d3[m]))
            diag = _diagonal_block(tfac * (ep + cp), u[i], omega[i], efac)
            ep = -0.5 * _outer(d1[m] + d1[m1], vec) / dl
            ep = 0.5 * kt * (beta * _rc(d1[m1]) + ep)
            ep = ep + kb * (_rc(d1[m]).T @ _rc(d1[m1]) / dl - 0.5 * st[0] * _rc(d2[m1])
                            - 0.5 * st[1] * _rc(d3[m1]))
            right = _off_block(tfac * ep, u[i], efac)
            left = np.zeros((3, 3))
        elif i == n - 1:
            st = active[n - 2]
            m0, m = n - 2, n - 1
            beta = -st[2] + 0.5 * (d2[m] @ d3[m0] - d2[m0] @ d3[m]) / dl
            vec = np.cross(d3[m0], d2[m]) - np.cross(d2[m0], d3[m])
            ep = -0.5 * _outer(d1[m0] + d1[m], vec) / dl
            ep = -0.5 * kt * (beta * _rc(d1[m]) + ep)
            ep = ep - kb * (_rc(d1[m0]).T @ _rc(d1[m]) / dl - 0.5 * st[0] * _rc(d2[m])
                            - 0.5 * st[1] * _rc(d3[m]))
            diag = _diagonal_block(tfac * (ep + cp), u[i], omega[i], efac)
            ep = 0.5 * _outer(d1[m0] + d1[m], vec) / dl
            ep = -0.5 * kt * (beta * _rc(d1[m0]) + ep)
            ep = ep - kb * (_rc(d1[m]) @ _rc(d1[m0]) / dl - 0.5 * st[0] * _rc(d2[m0])
                            - 0.5 * st[1] * _rc(d3[m0]))
            left = _off_block(tfac * ep, u[i], efac)
            right = np.zeros((3, 3))
        else:
            # the published code indexes the active moments of the right-hand joint i
            # for both joints of an interior segment
            st = active[i]
            m0, m, m1 = i - 1, i, i + 1
            beta = -st[2] + 0.5 * (d2[m1] @ d3[m] - d2[m] @ d3[m1]) / dl
            vec_r = np.cross(d3[m], d2[m1]) - np.cross(d2[m], d3[m1])
            epr = 0.5 * _outer(d1[m] + d1[m1], vec_r) / dl
            epr = 0.5 * kt * (beta * _rc(d1[m]) + epr)
            epr = epr + kb * (_rc(d1[m1]) @ _rc(d1[m]) / dl - 0.5 * st[0] * _rc(d2[m])
                              - 0.5 * st[1] * _rc(d3[m]))
            beta = -st[2] + 0.5 * (d2[m] @ d3[m0] - d2[m0] @ d3[m]) / dl
            vec_l = np.cross(d3[m0], d2[m]) - np.cross(d2[m0], d3[m])
            epl = -0.5 * _outer(d1[m0] + d1[m], vec_l) / dl
            epl = -0.5 * kt * (beta * _rc(d1[m]) + epl)
            epl = epl - kb * (_rc(d1[m0]).T @ _rc(d1[m]) / dl - 0.5 * st[0] * _rc(d2[m])
                              - 0.5 * st[1] * _rc(d3[m]))
            diag = _diagonal_block(tfac * (cp + epr + epl), u[i], omega[i], efac)
            ep = 0.5 * _outer(d1[m0] + d1[m], vec_l) / dl
            ep = -0.5 * kt * (beta * _rc(d1[m0]) + ep)
            ep = ep - kb * (_rc(d1[m]) @ _rc(d1[m0]) / dl - 0.5 * st[0] * _rc(d2[m0])
                            - 0.5 * st[1] * _rc(d3[m0]))
            left = _off_block(tfac * ep, u[i], efac)
            # (β is still the left-hand joint's here, as in the published code)
            ep = -0.5 * _outer(d1[m] + d1[m1], vec_r) / dl
            ep = 0.5 * kt * (beta * _rc(d1[m1]) + ep)
            ep = ep + kb * (_rc(d1[m]).T @ _rc(d1[m1]) / dl - 0.5 * st[0] * _rc(d2[m1])
                            - 0.5 * st[1] * _rc(d3[m1]))
            right = _off_block(tfac * ep, u[i], efac)
        for p in range(3):
            for q in range(3):
                jac[ro + 3 * i + p, 3 + 3 * i + q] = diag[p, q] + (1.0 if p == q else 0.0)
                if i > 0:
                    jac[ro + 3 * i + p, 3 + 3 * (i - 1) + q] = left[p, q]
                if i < n - 1:
                    jac[ro + 3 * i + p, 3 + 3 * (i + 1) + q] = right[p, q]
    # J_block_F: rows 3N … 6N-1, columns of λ
    ffac = dt * dl / (24.0 * math.pi * viscosity * radius**3)
    for j in range(n - 1):
        for seg in (j, j + 1):
            dm = _rc(d1[seg]).T
            um = _rc(u[seg]).T
            blk = ffac * (dm - 0.5 * (um @ dm) + (um @ (um @ dm)) / 12.0)
            for p in range(3):
                for q in range(3):
                    jac[ro + 3 * seg + p, lo + 3 * j + q] = blk[p, q]


def reference_jacobian(frames: np.ndarray, unknowns: np.ndarray, angular_velocities: np.ndarray,
                       active_moments: np.ndarray, *, dt: float, viscosity: float, radius: float,
                       spacing: float, bending_stiffness: float,
                       twist_stiffness: float) -> np.ndarray:
    """The published approximate Jacobian (6N, 6N) at an iterate.

    Parameters
    ----------
    frames : ndarray, shape (N, 3, 3)
        Material frames of the iterate (``[n, :, j]`` is ``d_{j+1}`` of segment ``n``).
    unknowns : ndarray, shape (6N,)
        The iterate ``(r₁, u, λ)`` (``u`` in rad, ``λ`` in force units).
    angular_velocities : ndarray, shape (N, 3)
        Segment angular velocities ``ω`` (rad per time) of the iterate, from the mobility.
    active_moments : ndarray, shape (N - 1, 3)
        Active moments of the step, along each joint's ``(d1, d2, d3)`` (force × length).
    dt : float
        Time step (time).
    viscosity, radius, spacing : float
        ``μ``, ``a`` (length), ``ΔL`` (length).
    bending_stiffness, twist_stiffness : float
        ``K_B``, ``K_T`` (force × length²).

    Returns
    -------
    ndarray, shape (6N, 6N)
    """
    n = frames.shape[0]
    jac = np.empty((6 * n, 6 * n))
    _assemble(np.ascontiguousarray(frames, dtype=float), np.ascontiguousarray(unknowns, float),
              np.ascontiguousarray(angular_velocities, dtype=float),
              np.ascontiguousarray(active_moments, dtype=float), float(dt), float(viscosity),
              float(radius), float(spacing), float(bending_stiffness), float(twist_stiffness),
              jac)
    return jac
