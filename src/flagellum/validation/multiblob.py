"""Rigid multiblob spheres: a converged reference for the sphere mobilities above a wall.

Each sphere of radius ``a`` is a rigid shell of ``M`` blobs (the vertices of an icosphere,
:func:`icosphere`: 12, 42, 162, 642, ... blobs for refinement levels 0, 1, 2, 3, ...) on a
sphere of geometric radius ``R_g``; each blob is an RPY sphere of radius ``a_b``, and blobs
interact through the translation–translation blocks of the RPY + wall (Swan & Brady 2007)
mobility of :func:`flagellum.hydro.mobility_matrix`. The method is the rigid multiblob of
Usabiaga, Delmotte, Donev et al. ("Hydrodynamics of suspensions of passively and actively
rotating colloids", 2016; "Rigid multiblob methods for suspensions", 2016); the code here is
our own.

Rigid-body constraint: with ``M_b`` the (3n, 3n) blob mobility and ``K`` the (3n, 6B) map
of each body's ``(U, Ω)`` to the velocities ``U + Ω × (x_blob − x_centre)`` of its blobs,
the blob forces ``λ`` solve ``M_b λ = K Y`` and the body forces and torques are ``Kᵀ λ``, so
the body mobility is ``N = (Kᵀ M_b⁻¹ K)⁻¹`` (6B, 6B), rows and columns particle-major
``(U_x, U_y, U_z, Ω_x, Ω_y, Ω_z)`` / ``(F, T)`` per body as in
:func:`flagellum.hydro.mobility_matrix`.

Calibration (:func:`calibrated_shell`): the blob radius is half the smallest blob spacing,
``a_b = s_min / 2`` (touching nearest blobs), and ``R_g`` is then fixed so that the
free-space rotational mobility of one shell is exactly ``1/(8πμa³)``; the translational one
then misses ``1/(6πμa)`` by a residual that falls with refinement (``docs/reports/wall.md``:
2.5, 1.8, 0.55, 0.13 % for levels 0–3). The rotational radius is matched because the
doublet is torque driven.

Limit near the wall: every blob must stay at least one blob radius above it, so a
sphere's centre can come no lower than :func:`lowest_height` ``= R_g |min z| + a_b`` (the
icosphere's lowest vertex, a pole from level 1 on); in units of ``a`` 1.12, 1.16, 1.09,
1.05 for levels 0–3.

Everything is in consistent units (lengths, viscosity ``μ``; mobilities as in
:func:`flagellum.hydro.mobility_matrix`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import scipy.linalg

from flagellum.hydro import mobility_matrix

__all__ = ["REFERENCE_HEIGHTS", "REFERENCE_LEVELS", "REFERENCE_SEPARATIONS", "Shell",
           "body_mobility", "calibrated_shell", "doublet_reference_table", "icosphere",
           "lowest_height", "multiblob_doublet_rate", "single_sphere_mobility"]

_PHI = (1.0 + math.sqrt(5.0)) / 2.0
_ICOSAHEDRON_VERTICES = (
    (-1, _PHI, 0), (1, _PHI, 0), (-1, -_PHI, 0), (1, -_PHI, 0), (0, -1, _PHI), (0, 1, _PHI),
    (0, -1, -_PHI), (0, 1, -_PHI), (_PHI, 0, -1), (_PHI, 0, 1), (-_PHI, 0, -1), (-_PHI, 0, 1),
)
_ICOSAHEDRON_FACES = (
    (0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
    (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9),
    (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1),
)


def _midpoint(verts: list[np.ndarray], midpoints: dict[tuple[int, int], int], i: int,
              j: int) -> int:
    """Index of the (new or existing) projected midpoint of edge ``(i, j)``."""
    key = (min(i, j), max(i, j))
    if key not in midpoints:
        m = verts[i] + verts[j]
        verts.append(m / np.linalg.norm(m))
        midpoints[key] = len(verts) - 1
    return midpoints[key]


@lru_cache(maxsize=8)
def _icosphere(level: int) -> np.ndarray:
    verts = [np.asarray(v, dtype=float) / math.hypot(*v) for v in _ICOSAHEDRON_VERTICES]
    faces = list(_ICOSAHEDRON_FACES)
    for _ in range(level):
        midpoints: dict[tuple[int, int], int] = {}
        refined = []
        for p, q, r in faces:
            pq = _midpoint(verts, midpoints, p, q)
            qr = _midpoint(verts, midpoints, q, r)
            rp = _midpoint(verts, midpoints, r, p)
            refined += [(p, pq, rp), (q, qr, pq), (r, rp, qr), (pq, qr, rp)]
        faces = refined
    out = np.array(verts)
    out.setflags(write=False)
    return out


def icosphere(level: int) -> np.ndarray:
    """Vertices of the icosahedron refined ``level`` times, on the unit sphere.

    Each refinement splits every triangle into four at the edge midpoints, projected onto
    the sphere: ``10·4^level + 2`` vertices (12, 42, 162, 642, 2562). The icosahedron is
    in its standard orientation (vertices cyclic in ``(0, ±1, ±φ)``), so every refinement
    is symmetric under the reflections ``x → −x``, ``y → −y``, ``z → −z``.

    Parameters
    ----------
    level : int
        Refinement level, ``>= 0``.

    Returns
    -------
    numpy.ndarray, shape (10·4^level + 2, 3)
        Unit vectors (read-only).
    """
    if int(level) != level or level < 0:
        raise ValueError(f"level must be a non-negative integer; got {level!r}")
    return _icosphere(int(level))


def _nearest_spacing(unit: np.ndarray) -> float:
    """Smallest distance between two vertices of ``unit`` (shape (M, 3))."""
    d2 = ((unit[:, None, :] - unit[None, :, :]) ** 2).sum(axis=2)
    np.fill_diagonal(d2, np.inf)
    return float(math.sqrt(d2.min()))


@dataclass(frozen=True)
class Shell:
    """A calibrated multiblob sphere (see :func:`calibrated_shell`).

    Attributes
    ----------
    level : int
        Icosphere refinement level.
    radius : float
        The sphere radius ``a`` it stands for (length).
    geometric_radius : float
        ``R_g``, the radius of the sphere the blob centres lie on (length).
    blob_radius : float
        ``a_b`` (length), half the smallest blob spacing.
    translational_radius : float
        ``1/(6πμ N_tt)`` of the shell in free space (length); equals ``radius`` up to the
        calibration residual.
    rotational_radius : float
        ``(1/(8πμ N_rr))^(1/3)`` in free space (length); equals ``radius`` (calibrated).
    """

    level: int
    radius: float
    geometric_radius: float
    blob_radius: float
    translational_radius: float
    rotational_radius: float

    @property
    def blobs(self) -> np.ndarray:
        """Blob offsets from the centre, ``R_g`` times :func:`icosphere`, shape (M, 3)."""
        return self.geometric_radius * icosphere(self.level)


def _tt_index(n: int) -> np.ndarray:
    """Rows ``6i + (0, 1, 2)`` of the translational velocities of n spheres, shape (3n,)."""
    return (6 * np.arange(n)[:, None] + np.arange(3)[None, :]).ravel()


def _tt_blocks(positions: np.ndarray, blob_radius: float, viscosity: float,
               wall: bool, chunk: int = 1500) -> np.ndarray:
    """Translation–translation blocks (3n, 3n) of the 6n×6n particle-major RPY mobility.

    Up to ``chunk`` blobs the whole :func:`flagellum.hydro.mobility_matrix` is formed;
    above, it is formed for pairs of chunks of blobs and only their tt blocks are kept
    (every pair block depends only on its two blobs, every self block on its one blob),
    so that the 6n×6n matrix (7.6 GB at 5124 blobs) never exists.
    """
    n = positions.shape[0]
    if n <= chunk:
        full = mobility_matrix(positions, blob_radius, viscosity, wall=wall)
        idx = _tt_index(n)
        return full[np.ix_(idx, idx)]
    size = chunk // 2
    bounds = list(range(0, n, size)) + [n]
    out = np.empty((3 * n, 3 * n))
    for p in range(len(bounds) - 1):
        lo_p, hi_p = bounds[p], bounds[p + 1]
        for q in range(p, len(bounds) - 1):
            lo_q, hi_q = bounds[q], bounds[q + 1]
            if p == q:
                sub = positions[lo_p:hi_p]
            else:
                sub = np.concatenate([positions[lo_p:hi_p], positions[lo_q:hi_q]])
            full = mobility_matrix(sub, blob_radius, viscosity, wall=wall)
            idx = _tt_index(sub.shape[0])
            tt = full[np.ix_(idx, idx)]
            del full
            count = hi_p - lo_p
            if p == q:
                out[3 * lo_p:3 * hi_p, 3 * lo_p:3 * hi_p] = tt
            else:
                block = tt[:3 * count, 3 * count:]
                out[3 * lo_p:3 * hi_p, 3 * lo_q:3 * hi_q] = block
                out[3 * lo_q:3 * hi_q, 3 * lo_p:3 * hi_p] = tt[3 * count:, :3 * count]
    return out


def _rigid_map(offsets: np.ndarray, bodies: int) -> np.ndarray:
    """``K`` (3Mb, 6b): body ``(U, Ω)`` to blob velocities ``U + Ω × d`` (``d`` the offsets)."""
    m = offsets.shape[0]
    k = np.zeros((3 * m * bodies, 6 * bodies))
    block = np.zeros((3 * m, 6))
    for c in range(3):
        block[c::3, c] = 1.0
    # Ω × d = -[d]× Ω: row (x) gets Ω_y d_z - Ω_z d_y, etc.
    dx, dy, dz = offsets[:, 0], offsets[:, 1], offsets[:, 2]
    block[0::3, 4], block[0::3, 5] = dz, -dy
    block[1::3, 3], block[1::3, 5] = -dz, dx
    block[2::3, 3], block[2::3, 4] = dy, -dx
    for b in range(bodies):
        k[3 * m * b:3 * m * (b + 1), 6 * b:6 * (b + 1)] = block
    return k


def body_mobility(centres: np.ndarray, shell: Shell, viscosity: float = 1.0,
                  wall: bool = False) -> np.ndarray:
    """Force–torque mobility of rigid multiblob spheres, ``N = (Kᵀ M_b⁻¹ K)⁻¹``.

    Parameters
    ----------
    centres : array_like, shape (B, 3)
        Sphere centres (length); with ``wall`` each at least :func:`lowest_height` above
        ``z = 0``.
    shell : Shell
        The calibrated shell of every sphere (same orientation for all).
    viscosity : float
        μ (force · time / length²).
    wall : bool
        Blob mobilities with the no-slip wall at ``z = 0`` (Swan & Brady 2007).

    Returns
    -------
    numpy.ndarray, shape (6B, 6B)
        Particle-major ``(U, Ω)`` per ``(F, T)`` of each sphere, units as
        :func:`flagellum.hydro.mobility_matrix`.

    Raises
    ------
    ValueError
        With ``wall``, if a blob is less than a blob radius above the wall.
    """
    centres = np.atleast_2d(np.asarray(centres, dtype=float))
    offsets = shell.blobs
    positions = (centres[:, None, :] + offsets[None, :, :]).reshape(-1, 3)
    if wall and positions[:, 2].min() < shell.blob_radius:
        raise ValueError(
            f"a blob is {positions[:, 2].min():.4g} above the wall, below the blob radius "
            f"{shell.blob_radius:.4g}: centres must be at least {lowest_height(shell):.4g} "
            "high at this level")
    mb = _tt_blocks(positions, shell.blob_radius, viscosity, wall)
    k = _rigid_map(offsets, centres.shape[0])
    factor = scipy.linalg.cho_factor(mb, lower=True, overwrite_a=True, check_finite=False)
    resistance = k.T @ scipy.linalg.cho_solve(factor, k, check_finite=False)
    return np.linalg.inv(0.5 * (resistance + resistance.T))


@lru_cache(maxsize=32)
def _calibration(level: int, spacing_ratio: float) -> tuple[float, float, float]:
    """``(R_g, a_b, R_t)`` over ``a`` of the unit-rotational-radius shell (free space)."""
    unit = icosphere(level)
    blob = spacing_ratio * _nearest_spacing(unit)
    probe = Shell(level, 1.0, 1.0, blob, 1.0, 1.0)
    n = body_mobility(np.zeros((1, 3)), probe, 1.0, wall=False)
    rot = (1.0 / (8.0 * math.pi * n[3, 3])) ** (1.0 / 3.0)
    trans = 1.0 / (6.0 * math.pi * n[0, 0])
    # everything scales with R_g at fixed a_b / R_g: rescale so that the rotational radius is 1
    return float(1.0 / rot), float(blob / rot), float(trans / rot)


def calibrated_shell(level: int, radius: float = 1.0, spacing_ratio: float = 0.5) -> Shell:
    """The shell of ``level`` whose free-space rotational mobility is ``1/(8πμa³)``.

    ``a_b = spacing_ratio · s_min`` (``s_min`` the smallest blob spacing); at fixed
    ``a_b/R_g`` the shell's hydrodynamic radii are proportional to ``R_g``, so one
    free-space computation fixes ``R_g``. The translational radius is left with the
    residual :attr:`Shell.translational_radius` ``/ a − 1``.

    Parameters
    ----------
    level : int
        Icosphere refinement level (0: 12 blobs, 1: 42, 2: 162, 3: 642).
    radius : float
        Sphere radius ``a`` (length).
    spacing_ratio : float
        ``a_b / s_min``; 0.5 (nearest blobs touch) as in Usabiaga et al.

    Returns
    -------
    Shell
    """
    rg, blob, trans = _calibration(int(level), float(spacing_ratio))
    a = float(radius)
    return Shell(int(level), a, float(rg * a), float(blob * a), float(trans * a), a)


def lowest_height(shell: Shell) -> float:
    """Lowest centre height at which every blob is a blob radius above the wall (length).

    ``R_g |min_k z_k| + a_b`` over the icosphere vertices ``z_k``.
    """
    return float(shell.geometric_radius * -icosphere(shell.level)[:, 2].min()
                 + shell.blob_radius)


def single_sphere_mobility(h_over_a: float | None, level: int) -> np.ndarray:
    """Bulk-normalised mobility of one multiblob sphere (``a = μ = 1``) at height ``h``.

    Parameters
    ----------
    h_over_a : float or None
        Centre height over ``a``; ``None`` for free space.
    level : int
        Refinement level.

    Returns
    -------
    numpy.ndarray, shape (6, 6)
        ``N`` with ``a = μ = 1`` (translation in units of ``1/(μa)``, rotation
        ``1/(μa³)``, couplings ``1/(μa²)``); e.g. ``6π N[0, 0]`` is the parallel mobility
        over the bulk one, ``6π N[0, 4]`` the coupling ``U_x/T_y`` over ``1/(6πμa²)``.
    """
    shell = calibrated_shell(level)
    wall = h_over_a is not None
    z = float(h_over_a) if wall else 0.0
    return body_mobility(np.array([[0.0, 0.0, z]]), shell, 1.0, wall=wall)


def multiblob_doublet_rate(h_over_a: float, r_over_a: float, level: int, *,
                           wall: bool = True) -> float:
    """``8πμa³Ω/T`` of the twisted doublet (:mod:`flagellum.validation.doublet`) by multiblob.

    Centres ``(∓r/2, 0, h)``, torques ``+T e_x`` on sphere 1 and ``−T e_x`` on sphere 2,
    no forces; ``Ω = (U_y,2 − U_y,1)/r``.

    Parameters
    ----------
    h_over_a, r_over_a : float
        Height and separation over ``a``; ``h ≥`` :func:`lowest_height` / a at ``level``,
        ``r > 2 R_g/a`` (shells not interpenetrating).
    level : int
        Refinement level (642 blobs a sphere at 3: about 2 CPU s).
    wall : bool
        ``False``: the same two shells in free space (rate 0 by symmetry).

    Returns
    -------
    float
        Dimensionless rate, same sign convention as
        :func:`flagellum.validation.doublet.doublet_rotation_rate`.

    Raises
    ------
    ValueError
        Below the lowest height, or for interpenetrating shells.
    """
    shell = calibrated_shell(level)
    r = float(r_over_a)
    if r <= 2.0 * shell.geometric_radius:
        raise ValueError(f"r/a = {r:g}: the shells (R_g/a = {shell.geometric_radius:.4g}) "
                         "interpenetrate")
    centres = np.array([[-0.5 * r, 0.0, float(h_over_a)], [0.5 * r, 0.0, float(h_over_a)]])
    n = body_mobility(centres, shell, 1.0, wall=wall)
    ft = np.zeros(12)
    ft[3], ft[9] = 1.0, -1.0
    v = n @ ft
    return float(8.0 * math.pi * (v[7] - v[1]) / r)


#: Separations r/a of the reference table (r = 2a, touching, is excluded: the two shells'
#: facing blobs overlap and the sliding gap is not resolved).
REFERENCE_SEPARATIONS: tuple[float, ...] = (2.3, 3.0, 4.0, 6.0)
#: Heights h/a of the reference table: those of the doublet table reachable at level 2.
REFERENCE_HEIGHTS: tuple[float, ...] = (1.1, 1.2, 1.3, 1.5, 1.75, 2.0, 2.5, 3.0, 4.0, 5.0,
                                        7.0, 10.0)
#: Refinement levels of the reference table; the last is the reference value.
REFERENCE_LEVELS: tuple[int, ...] = (0, 1, 2, 3)


def doublet_reference_table(separations: tuple[float, ...] = REFERENCE_SEPARATIONS,
                            heights: tuple[float, ...] = REFERENCE_HEIGHTS,
                            levels: tuple[int, ...] = REFERENCE_LEVELS
                            ) -> dict[tuple[float, float], tuple[float | None, ...]]:
    """Multiblob doublet rates at every (r/a, h/a) and level (about a minute of CPU).

    Parameters
    ----------
    separations, heights : tuple of float
        r/a and h/a.
    levels : tuple of int
        Refinement levels.

    Returns
    -------
    dict
        ``(r/a, h/a) -> (rate at each level)``, ``None`` where the level cannot reach the
        height (:func:`lowest_height`). The shipped table is
        :data:`flagellum.validation._doublet_reference.TABLE`.
    """
    table: dict[tuple[float, float], tuple[float | None, ...]] = {}
    for r in separations:
        for h in heights:
            values: list[float | None] = []
            for level in levels:
                if h < lowest_height(calibrated_shell(level)):
                    values.append(None)
                else:
                    values.append(multiblob_doublet_rate(h, r, level))
            table[(r, h)] = tuple(values)
    return table


def _format_table_module(table: dict[tuple[float, float], tuple[float | None, ...]],
                         cpu: float, residual: float) -> str:
    """Python source of :mod:`flagellum.validation._doublet_reference` for ``table``."""
    lines = [
        '"""Shipped multiblob reference of the twisted doublet (generated, do not edit).',
        "",
        f"Written by ``python -m flagellum.validation.multiblob`` ({cpu:.0f} CPU s); see",
        ":mod:`flagellum.validation.multiblob`.",
        '"""',
        "",
        "#: Refinement levels of each entry (blobs per sphere: 10·4^level + 2).",
        f"LEVELS: tuple[int, ...] = {REFERENCE_LEVELS!r}",
        "#: R_t/a − 1 of the finest level's shell (its translational calibration residual).",
        f"TRANSLATION_RESIDUAL: float = {residual!r}",
        "#: (r/a, h/a) -> 8πμa³Ω/T at each of LEVELS (None: the level cannot reach h).",
        "TABLE: dict[tuple[float, float], tuple[float | None, ...]] = {",
    ]
    for (r, h), values in table.items():
        lines.append(f"    ({r!r}, {h!r}): (")
        lines += [f"        {'None' if v is None else repr(v)}," for v in values]
        lines.append("    ),")
    lines.append("}")
    return "\n".join(lines) + "\n"


def _write_table_module() -> str:
    """Compute the reference table and return its module's source.

    Regenerate with ``python -m flagellum.validation.multiblob >
    src/flagellum/validation/_doublet_reference.py`` (about a minute of CPU).
    """
    import time

    start = time.process_time()
    table = doublet_reference_table()
    cpu = time.process_time() - start
    residual = calibrated_shell(REFERENCE_LEVELS[-1]).translational_radius - 1.0
    return _format_table_module(table, cpu, residual)


if __name__ == "__main__":  # pragma: no cover
    import sys

    sys.stdout.write(_write_table_module())
