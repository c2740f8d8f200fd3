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
``λ``); the ``r₁`` and ``u`` columns from local differences of the one frame
each ``u_i`` moves, plus the restoring part of the steric repulsion between
segments in contact (:class:`~flagellum.forces.StericRepulsion`, see
:func:`_steric_pairs`; other external forces are left out). The matrix is
LU-factorised once, in single precision where a probe solve shows that to be accurate
to :data:`SINGLE_PRECISION_LIMIT` and the system has at most
:data:`SINGLE_PRECISION_MAX_SIZE` unknowns (else in double); Broyden's rank-one corrections are
kept as vectors on top of the factorisation (:class:`InverseJacobian`), so each
iteration costs one triangular solve pair and ``O(k n)`` for ``k`` corrections.
Where Broyden stops depends only on the residual and the tolerance, never on
this approximation.
"""

from __future__ import annotations

import numba
import numpy as np
from scipy.linalg import lapack

from flagellum.forces import StericRepulsion
from flagellum.rod.kirchhoff import joint_moment
from flagellum.rotations import (
    dexp_inv,
    dexp_inv_coefficient,
    dexp_inv_with,
    exp_map,
    quat_mul,
    rotation_matrix,
)
from flagellum.solver._lapack import getrs, getrs_single
from flagellum.solver.residual import StepResidual


class SelfMobility:
    """Isolated-sphere mobility: ``v = F / (6πμa)``, ``ω = T / (8πμa³)`` (block diagonal)."""

    #: diagonal (:func:`flagellum.hydro.base.mobility_is_symmetric`)
    symmetric = True

    def __init__(self, segments: int, radius: float, viscosity: float) -> None:
        diag = np.tile(
            np.r_[np.full(3, 1.0 / (6 * np.pi * viscosity * radius)),
                  np.full(3, 1.0 / (8 * np.pi * viscosity * radius**3))],
            segments,
        )
        self._matrix = np.diag(diag)

    def mobility(self, positions: np.ndarray, tangents: np.ndarray,
                 out: np.ndarray | None = None) -> np.ndarray:
        """The constant (6N, 6N) self-mobility matrix (a copy, or written into ``out``)."""
        if out is None:
            return self._matrix.copy()
        out[:] = self._matrix
        return out


class FrozenMobility:
    """A fixed mobility matrix, whatever the configuration."""

    def __init__(self, matrix: np.ndarray) -> None:
        self.matrix = matrix

    def mobility(self, positions: np.ndarray, tangents: np.ndarray,
                 out: np.ndarray | None = None) -> np.ndarray:
        """The stored (6N, 6N) matrix (a copy, or written into ``out``)."""
        if out is None:
            return self.matrix.copy()
        out[:] = self.matrix
        return out


@numba.njit(cache=True)
def _constraint_columns(mobility: np.ndarray, frames: np.ndarray, unknowns: np.ndarray,
                        bh: float, spacing: float, jac: np.ndarray) -> None:
    """Exact ``∂f/∂λ`` columns for a frozen mobility (written into ``jac[:, 3+3N:]``)."""
    n = frames.shape[0]
    size = 6 * n
    half = 0.5 * spacing
    w = np.empty(size)
    u = np.empty((n, 3))
    coef = np.empty(n)
    om = np.empty(3)
    g = np.empty(3)
    cross = np.empty((2, 3))
    for i in range(n):
        for q in range(3):
            u[i, q] = unknowns[3 + 3 * i + q]
        coef[i] = dexp_inv_coefficient(u[i])
    for j in range(n - 1):
        for k in range(3):
            # ΔFT of a unit λ_j along e_k: F_j -= e_k, F_{j+1} += e_k,
            # T_j -= (ΔL/2) t_j × e_k, T_{j+1} -= (ΔL/2) t_{j+1} × e_k
            for a in range(2):
                t0 = frames[j + a, 0, 0]
                t1 = frames[j + a, 1, 0]
                t2 = frames[j + a, 2, 0]
                # t × e_k
                if k == 0:
                    cross[a, 0], cross[a, 1], cross[a, 2] = 0.0, t2, -t1
                elif k == 1:
                    cross[a, 0], cross[a, 1], cross[a, 2] = -t2, 0.0, t0
                else:
                    cross[a, 0], cross[a, 1], cross[a, 2] = t1, -t0, 0.0
            b0 = 6 * j + 3
            b1 = 6 * (j + 1) + 3
            x0, x1, x2 = cross[0, 0], cross[0, 1], cross[0, 2]
            y0, y1, y2 = cross[1, 0], cross[1, 1], cross[1, 2]
            # down the columns of the mobility (contiguous when it is in Fortran order)
            for r in range(size):
                acc = -mobility[r, 6 * j + k] + mobility[r, 6 * (j + 1) + k]
                acc -= half * (mobility[r, b0] * x0 + mobility[r, b0 + 1] * x1
                               + mobility[r, b0 + 2] * x2)
                acc -= half * (mobility[r, b1] * y0 + mobility[r, b1 + 1] * y1
                               + mobility[r, b1 + 2] * y2)
                w[r] = acc
            col = 3 + 3 * n + 3 * j + k
            for i in range(n):
                for q in range(3):
                    jac[3 * i + q, col] = -bh * w[6 * i + q]
                    om[q] = w[6 * i + 3 + q]
                dexp_inv_with(u[i], coef[i], om, g)
                for q in range(3):
                    jac[3 * n + 3 * i + q, col] = -bh * g[q]


@numba.njit(cache=True)
def _steric_pairs(positions: np.ndarray, radius: float, strength: float,
                  exact: bool = False):
    """The pairs in steric contact and the stiffness ``K`` the Jacobian gives each (3×3).

    For the law of :func:`flagellum.forces.add_steric`, ``F_m = −F_p = G w³ D`` with
    ``D = r_m − r_p``, ``w = (χ − |D|²)/(χ − 4a²)``, the exact stiffness is
    ``∂F_m/∂D = G w² (w I − 6 D Dᵀ/(χ − 4a²))`` (``exact=True``, for tests). Its
    isotropic part, and the part along ``D`` where the repulsion grows with the
    separation (deep overlap), push the pair apart faster the more it moves: they make
    the step's Jacobian ``I − βh M K`` nearly singular where segments overlap (Broyden
    then diverged in more steps than without any steric term). The Jacobian keeps the
    restoring part only: ``K = min(0, G w² (w − 6|D|²/(χ − 4a²))) D̂ D̂ᵀ``.

    Returns ``(m, p, K)``: int arrays of shape (P,) and K of shape (P, 3, 3); empty when
    ``strength`` is 0.
    """
    n = positions.shape[0]
    chi = 1.21 * 4.0 * radius * radius
    denom = chi - 4.0 * radius * radius
    count = 0
    if strength != 0.0:
        for m in range(n):
            for p in range(m + 2, n):
                d2 = 0.0
                for q in range(3):
                    d = positions[m, q] - positions[p, q]
                    d2 += d * d
                if d2 < chi:
                    count += 1
    pm = np.empty(count, dtype=np.int64)
    pp = np.empty(count, dtype=np.int64)
    pk = np.zeros((count, 3, 3))
    k = 0
    if count > 0:
        dv = np.empty(3)
        for m in range(n):
            for p in range(m + 2, n):
                d2 = 0.0
                for q in range(3):
                    dv[q] = positions[m, q] - positions[p, q]
                    d2 += dv[q] * dv[q]
                if d2 < chi:
                    w = (chi - d2) / denom
                    if exact:
                        for a in range(3):
                            for b in range(3):
                                pk[k, a, b] = -strength * w * w * 6.0 * dv[a] * dv[b] / denom
                            pk[k, a, a] += strength * w * w * w
                    elif d2 > 0.0:  # along D only, where restoring
                        along = min(0.0, strength * w * w * (w - 6.0 * d2 / denom)) / d2
                        for a in range(3):
                            for b in range(3):
                                pk[k, a, b] = along * dv[a] * dv[b]
                    pm[k] = m
                    pp[k] = p
                    k += 1
    return pm, pp, pk


@numba.njit(cache=True)
def _configuration_columns(
    mobility: np.ndarray,
    unknowns: np.ndarray,
    old_quaternions: np.ndarray,
    quaternions: np.ndarray,
    frames: np.ndarray,
    constraint_forces: np.ndarray,
    active_moments: np.ndarray,
    velocities: np.ndarray,
    spacing: float,
    bending_stiffness: float,
    twist_stiffness: float,
    bh: float,
    pairs_m: np.ndarray,
    pairs_p: np.ndarray,
    pairs_k: np.ndarray,
    jac: np.ndarray,
) -> None:
    """``∂f/∂r₁`` and ``∂f/∂u`` columns for a frozen mobility.

    Each orientation increment ``u_i`` moves only segment ``i``'s frame: the
    robot-arm positions downstream of it, the moments of its two joints and the
    constraint torques on it. Those changes are differenced (step 1e-7) locally,
    mapped through the frozen mobility, and assembled with the exact dependence
    of the residual on ``u_i`` itself (the identity and ``dexp⁻¹_u``).

    The steric repulsion enters through the contact pairs ``m < p`` and the stiffness
    ``K = ∂F_m/∂D`` of each (:func:`_steric_pairs`), ``D = r_m − r_p``, ``F_p = −F_m``:
    ``D`` moves with the frames ``m … p`` only, ``∂D/∂u_i = −c (ΔL/2) ∂t_i/∂u_i`` with
    ``c = 1`` at ``i = m, p`` and 2 between.
    """
    n = frames.shape[0]
    n_pairs = pairs_m.shape[0]
    dforce = np.empty(3)
    size = 6 * n
    half = 0.5 * spacing
    eps = 1e-7
    e = np.empty(4)
    qn = np.empty(4)
    rn = np.empty((3, 3))
    up = np.empty(3)
    u = np.empty(3)
    om = np.empty(3)
    g0 = np.empty(3)
    g1 = np.empty(3)
    w = np.empty(size)
    dtorque = np.zeros((3, 3))  # torque changes on segments i-1, i, i+1
    m_new = np.empty(3)
    # the joints' moments at the linearisation point, once (every column differences them)
    m_joint = np.empty((max(n - 1, 0), 3))
    for jt in range(n - 1):
        joint_moment(quaternions[jt], quaternions[jt + 1], active_moments[jt], spacing,
                     bending_stiffness, twist_stiffness, m_joint[jt])
    us = np.empty((n, 3))
    coef = np.empty(n)
    for s in range(n):
        for q in range(3):
            us[s, q] = unknowns[3 + 3 * s + q]
        coef[s] = dexp_inv_coefficient(us[s])
    for c in range(3 + 3 * n):
        for r in range(size):
            jac[r, c] = 0.0
    # r₁ columns: every robot-arm position moves with r₁
    for k in range(3):
        for p in range(n):
            jac[3 * p + k, k] = 1.0
    for i in range(n):
        for k in range(3):
            col = 3 + 3 * i + k
            for q in range(3):
                up[q] = unknowns[3 + 3 * i + q]
            up[k] += eps
            exp_map(up, e)
            quat_mul(e, old_quaternions[i], qn)
            rotation_matrix(qn, rn)
            dtorque[:, :] = 0.0
            # joints i-1 (segments i-1, i) and i (segments i, i+1)
            if i > 0:
                joint_moment(quaternions[i - 1], qn, active_moments[i - 1], spacing,
                             bending_stiffness, twist_stiffness, m_new)
                for q in range(3):
                    dm = (m_new[q] - m_joint[i - 1, q]) / eps
                    dtorque[0, q] += dm
                    dtorque[1, q] -= dm
            if i < n - 1:
                joint_moment(qn, quaternions[i + 1], active_moments[i], spacing,
                             bending_stiffness, twist_stiffness, m_new)
                for q in range(3):
                    dm = (m_new[q] - m_joint[i, q]) / eps
                    dtorque[1, q] += dm
                    dtorque[2, q] -= dm
            # constraint torques on segment i: -(ΔL/2) t_i × (λ_{i-1} + λ_i)
            lx = 0.0
            ly = 0.0
            lz = 0.0
            if i > 0:
                lx += constraint_forces[i - 1, 0]
                ly += constraint_forces[i - 1, 1]
                lz += constraint_forces[i - 1, 2]
            if i < n - 1:
                lx += constraint_forces[i, 0]
                ly += constraint_forces[i, 1]
                lz += constraint_forces[i, 2]
            dt0 = (rn[0, 0] - frames[i, 0, 0]) / eps
            dt1 = (rn[1, 0] - frames[i, 1, 0]) / eps
            dt2 = (rn[2, 0] - frames[i, 2, 0]) / eps
            dtorque[1, 0] -= half * (dt1 * lz - dt2 * ly)
            dtorque[1, 1] -= half * (dt2 * lx - dt0 * lz)
            dtorque[1, 2] -= half * (dt0 * ly - dt1 * lx)
            # w = M ΔFT, down the torque columns of segments i-1, i, i+1 (contiguous in
            # Fortran order)
            for r in range(size):
                w[r] = 0.0
            for a in range(3):
                seg = i - 1 + a
                if seg < 0 or seg >= n:
                    continue
                base = 6 * seg + 3
                d0 = dtorque[a, 0]
                d1 = dtorque[a, 1]
                d2 = dtorque[a, 2]
                for r in range(size):
                    w[r] += (mobility[r, base] * d0 + mobility[r, base + 1] * d1
                             + mobility[r, base + 2] * d2)
            # steric pairs whose separation this frame moves: w += M (ΔF_m e_m − ΔF_m e_p)
            for pr in range(n_pairs):
                m = pairs_m[pr]
                p = pairs_p[pr]
                if i < m or i > p:
                    continue
                c = -half if (i == m or i == p) else -spacing
                for q in range(3):
                    dforce[q] = c * (pairs_k[pr, q, 0] * dt0 + pairs_k[pr, q, 1] * dt1
                                     + pairs_k[pr, q, 2] * dt2)
                for r in range(size):
                    w[r] += (mobility[r, 6 * m] - mobility[r, 6 * p]) * dforce[0] \
                        + (mobility[r, 6 * m + 1] - mobility[r, 6 * p + 1]) * dforce[1] \
                        + (mobility[r, 6 * m + 2] - mobility[r, 6 * p + 2]) * dforce[2]
            # position rows: robot arm, then - βh v
            for p in range(n):
                if p < i:
                    mult = 0.0
                elif p == i:
                    mult = 1.0 if i > 0 else 0.0
                else:
                    mult = 2.0 if i > 0 else 1.0
                jac[3 * p, col] = mult * half * dt0 - bh * w[6 * p]
                jac[3 * p + 1, col] = mult * half * dt1 - bh * w[6 * p + 1]
                jac[3 * p + 2, col] = mult * half * dt2 - bh * w[6 * p + 2]
            # orientation rows: - βh dexp⁻¹_{u_s}(Δω_s), plus the own-u terms of segment i
            for s in range(n):
                for q in range(3):
                    om[q] = w[6 * s + 3 + q]
                dexp_inv_with(us[s], coef[s], om, g0)
                for q in range(3):
                    jac[3 * n + 3 * s + q, col] = -bh * g0[q]
            for q in range(3):
                u[q] = unknowns[3 + 3 * i + q]
                om[q] = velocities[6 * i + 3 + q]
            dexp_inv(u, om, g0)
            dexp_inv(up, om, g1)
            for q in range(3):
                jac[3 * n + 3 * i + q, col] -= bh * (g1[q] - g0[q]) / eps
            jac[3 * n + 3 * i + k, col] += 1.0


def approximate_jacobian(residual: StepResidual, unknowns: np.ndarray,
                         mobility: np.ndarray, *, steric: bool = True,
                         exact_steric: bool = False,
                         out: np.ndarray | None = None,
                         configured: bool = False) -> np.ndarray:
    """Jacobian (6N, 6N) of ``residual`` at ``unknowns`` with the mobility frozen at ``mobility``.

    Parameters
    ----------
    residual : StepResidual
        A residual prepared with the step's history and driving (its
        hydrodynamics is not used: ``mobility`` replaces it).
    unknowns : ndarray, shape (6N,)
        Where to linearise.
    mobility : ndarray, shape (6N, 6N)
        The frozen mobility.
    steric : bool
        Carry the restoring part of the steric repulsion of segments in contact
        (default, :func:`_steric_pairs`); False leaves it out (the stepper does for the
        authors' couplings: ``Stepper``).
    exact_steric : bool
        Differentiate the steric repulsion exactly instead (for tests: the result then
        equals finite differences of the residual with the mobility frozen).
    out : ndarray, shape (6N, 6N), Fortran order, optional
        Where to write it (the stepper reuses one buffer: a fresh 720 KB array at N = 50
        costs its page faults, about as much as the configuration columns).
    configured : bool
        The residual is already configured at ``unknowns`` (its last ``configure`` was
        there): skip doing it again.

    Returns
    -------
    ndarray, shape (6N, 6N)
    """
    x = np.array(unknowns, dtype=float)
    size = x.size
    if out is None:
        jac = np.empty((size, size), order="F")  # column by column, as getrf wants it
    elif out.shape == (size, size) and out.dtype == np.float64 and out.flags.f_contiguous:
        jac = out
    else:
        raise ValueError(f"out must be a Fortran-ordered float64 array of shape ({size}, "
                         f"{size}); got {out.dtype} of shape {out.shape}")
    if not configured:
        residual.configure(x)
    radius, strength = _steric_law(residual) if steric or exact_steric else (0.0, 0.0)
    pairs = _steric_pairs(residual.positions, radius, strength, exact_steric)
    velocities = mobility @ residual.force_torque.reshape(-1)
    rod = residual.rod
    c = residual.coefficients
    bh = c.beta * c.step
    n = rod.segments
    # The columns below read the mobility down its columns (``M[:, k]`` for the segments a
    # column's forces act on): in Fortran order those reads are contiguous, and the
    # assembly takes half the time or less (the sums are the same, in the same order).
    mobility = np.asfortranarray(mobility)
    _configuration_columns(
        mobility, x, residual.old_quaternions, residual.quaternions, residual.frames,
        x[3 + 3 * n:].reshape(n - 1, 3), residual.active_moments, velocities, rod.spacing,
        rod.bending_stiffness, rod.twist_stiffness, bh, *pairs, jac,
    )
    _constraint_columns(mobility, residual.frames, x, bh, rod.spacing, jac)
    return jac


def _steric_law(residual: StepResidual) -> tuple[float, float]:
    """``(a, G)`` of the residual's steric repulsion (the sum of G if there are several
    of the same radius); ``(radius, 0)`` when it has none."""
    radius, strength = residual.rod.radius, 0.0
    for force in residual.forces:
        if isinstance(force, StericRepulsion):
            if strength and force.radius != radius:
                raise ValueError("approximate_jacobian: steric repulsions of different "
                                 "radii are not supported")
            radius = force.radius
            strength += force.strength
    return radius, strength


def finite_difference_jacobian(residual, unknowns: np.ndarray,
                               value: np.ndarray | None = None) -> np.ndarray:
    """Forward-difference Jacobian ``∂f/∂X`` (n, n) of a residual.

    The Kirchhoff rod's tests check its analytic Jacobian against it; the Cosserat rod
    starts Broyden from it (:meth:`flagellum.cosserat.solver.CosseratResidual.jacobian`).

    Parameters
    ----------
    residual : callable
        ``residual(x, out=None) -> f`` (n,), writing into ``out`` when given (a
        :class:`~flagellum.solver.residual.StepResidual`, the Cosserat residual).
    unknowns : ndarray, shape (n,)
        Where to differentiate.
    value : ndarray, shape (n,), optional
        ``residual(unknowns)``, where the caller has it.

    Notes
    -----
    Steps are ``1e-7 max(1, |X_i|)``.
    """
    x = np.array(unknowns, dtype=float)
    f0 = residual(x).copy() if value is None else value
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
    """``out += Σ_{m<k} a_m (b_m · v)``: two BLAS products, ``s = B v`` and ``out += Aᵀ s``."""
    s = np.dot(b[:k], v)
    out += np.dot(a[:k].T, s)


@numba.njit(cache=True)
def apply_inverse(lu_single: np.ndarray, lu_double: np.ndarray, pivots: np.ndarray,
                  corr_a: np.ndarray, corr_b: np.ndarray, count: int, v: np.ndarray,
                  out: np.ndarray) -> None:
    """``out = H v`` with ``H = J₀⁻¹ + Σ_m a_m b_mᵀ`` (the first ``count`` corrections).

    Parameters
    ----------
    lu_single : ndarray, shape (n, n) or (0, 0), float32, Fortran order
        Single-precision LU factors of ``J₀`` (used when ``lu_double`` is empty).
    lu_double : ndarray, shape (n, n) or (0, 0), float64, Fortran order
        Double-precision LU factors of ``J₀`` (:attr:`InverseJacobian.factors`).
    pivots : ndarray, shape (n,), int32
        LAPACK's 1-based pivots (:attr:`InverseJacobian.lapack_pivots`).
    corr_a, corr_b : ndarray, shape (capacity, n)
        Broyden's corrections ``a_m``, ``b_m``.
    count : int
        Corrections in use.
    v : ndarray, shape (n,)
        The vector.
    out : ndarray, shape (n,)
        ``H v`` (must not alias ``v``).
    """
    out[:] = v
    if lu_double.shape[0] > 0:
        getrs(lu_double, pivots, out)
    else:
        getrs_single(lu_single, pivots, out)
    if count:
        _add_memory(corr_a, corr_b, count, v, out)


#: Largest relative error ``max|x̂ − x| / max|x|`` of the probe solve with which the single-
#: precision factors are kept (:meth:`InverseJacobian.factorise`). The approximate Jacobian
#: is itself some per cent from the true one (the frozen mobility), and Broyden corrects
#: whatever is left. At N = 50 the probe error is 0.03-1.4 % (median 0.1-0.2 %), and the
#: iteration counts are those of double-precision factors (S = 9, A = 15, k = 4π: the
#: same 2,697 iterations in 400 steps).
SINGLE_PRECISION_LIMIT = 1e-2

#: Largest Jacobian (rows) whose factorisation is tried in single precision. Above it the
#: probe fails most of the time (N = 200, 1,200 rows: errors of 4-70 %), and a failed try
#: costs a single-precision factorisation on top of the double one; at N = 50 and 100 it
#: passes in 80-100 % of the refreshes (2026-12-16, the benchmark's cases).
SINGLE_PRECISION_MAX_SIZE = 600

_EMPTY_SINGLE = np.empty((0, 0), dtype=np.float32, order="F")
_EMPTY_DOUBLE = np.empty((0, 0), dtype=np.float64, order="F")
_PROBES: dict[int, np.ndarray] = {}


def _probe(size: int) -> np.ndarray:
    """A fixed pseudo-random vector (size,) of unit entries' scale, the same every call."""
    if size not in _PROBES:
        _PROBES[size] = np.random.default_rng(20261216).standard_normal(size)
    return _PROBES[size]


class InverseJacobian:
    """``H = J₀⁻¹ + Σ_m a_m b_mᵀ``: an LU-factorised Jacobian plus Broyden's corrections.

    Parameters
    ----------
    lu : ndarray, shape (n, n), float32 or float64
        LU factors of ``J₀`` (LAPACK ``getrf`` layout, Fortran order); their precision is
        the precision of the triangular solves.
    pivots : ndarray, shape (n,)
        Pivot indices of ``getrf``.
    step : float
        The effective step ``β h`` that ``J₀`` was computed for.
    capacity : int
        Most rank-one corrections kept; when full, :attr:`full` becomes True.
    """

    def __init__(self, lu: np.ndarray, pivots: np.ndarray, step: float,
                 capacity: int = 100) -> None:
        if lu.dtype not in (np.float32, np.float64):
            raise TypeError(f"LU factors must be float32 or float64, not {lu.dtype}")
        self.lu = np.asfortranarray(lu)
        self.pivots = pivots
        #: LAPACK's 1-based pivots (int32), for the compiled ``getrs``
        self.lapack_pivots = (np.asarray(pivots) + 1).astype(np.int32)
        single = self.lu.dtype == np.float32
        #: ``(single, double)`` factors for :func:`apply_inverse` (the other one empty)
        self.factors = (self.lu, _EMPTY_DOUBLE) if single else (_EMPTY_SINGLE, self.lu)
        self.step = float(step)
        n = lu.shape[0]
        self.a = np.empty((capacity, n))
        self.b = np.empty((capacity, n))
        self.count = 0

    @property
    def precision(self) -> str:
        """``"single"`` or ``"double"``: the precision of the LU factors."""
        return "single" if self.lu.dtype == np.float32 else "double"

    @classmethod
    def factorise(cls, jacobian: np.ndarray, step: float, capacity: int = 100,
                  overwrite: bool = False) -> InverseJacobian:
        """LU-factorise ``jacobian`` (raises ``numpy.linalg.LinAlgError`` if singular).

        Up to :data:`SINGLE_PRECISION_MAX_SIZE` rows the factorisation is tried in single
        precision first (LAPACK ``sgetrf``, about 2/3 of ``dgetrf``'s time at n = 300, and
        ``sgetrs`` then a third faster than ``dgetrs``): the factors are kept when a probe
        solve ``J x = J p`` recovers the fixed vector ``p`` to
        :data:`SINGLE_PRECISION_LIMIT`, and the matrix is factorised in double precision
        otherwise (and always above that size). The factors only start Broyden's
        iteration, whose converged step depends on the residual and the tolerance alone.

        With ``overwrite``, a Fortran-ordered ``jacobian`` may be factorised in place (no
        copy) when the double-precision factorisation is needed.
        """
        jac = np.asfortranarray(jacobian, dtype=float)
        if jac.shape[0] <= SINGLE_PRECISION_MAX_SIZE:
            probe = _probe(jac.shape[0])
            rhs = jac @ probe
            lu, piv, info = lapack.sgetrf(jac.astype(np.float32, order="F"), overwrite_a=True)
            if info == 0 and np.all(np.isfinite(lu)):
                solved = lapack.sgetrs(lu, piv, rhs.astype(np.float32))[0]
                error = np.max(np.abs(solved - probe)) / np.max(np.abs(probe))
                if error <= SINGLE_PRECISION_LIMIT:
                    return cls(lu, piv, step, capacity)
        lu, piv, info = lapack.dgetrf(jac, overwrite_a=overwrite)
        if info != 0:
            raise np.linalg.LinAlgError(f"approximate Jacobian is singular (getrf info {info})")
        return cls(lu, piv, step, capacity)

    @property
    def full(self) -> bool:
        """Whether the correction memory is full."""
        return self.count >= self.a.shape[0]

    def apply(self, v: np.ndarray, out: np.ndarray) -> None:
        """``out = H v`` for ``v`` of shape (n,) (the compiled solver's own kernel)."""
        apply_inverse(*self.factors, self.lapack_pivots, self.a, self.b, self.count,
                      np.ascontiguousarray(v, dtype=float), out)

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
        # the factors' dtype is the precision they were computed in (float64 in checkpoints
        # written before single-precision factors): kept, so a resumed run goes on exactly
        inv = cls(np.asfortranarray(arrays["lu"]), np.asarray(arrays["pivots"], dtype=np.int32),
                  step, capacity)
        k = arrays["corrections_a"].shape[0]
        inv.a[:k] = arrays["corrections_a"]
        inv.b[:k] = arrays["corrections_b"]
        inv.count = k
        return inv
