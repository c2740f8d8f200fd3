"""Drag of a rigid slender rod translating parallel to a wall (thesis sec. 7.4, fig. 7.9).

The rod is the thesis's filament made rigid: ``N = 50`` touching spheres of radius ``a``,
spacing ``2a``, so ``L = 2Na`` and ``L/a = 100``, along ``e_x`` with every centre at height
``h`` above the wall ``z = 0``. For a rigid translation ``U`` without rotation every sphere
has velocity ``U`` and angular velocity 0; the forces and torques follow from the
mobility, ``(F, T) = M⁻¹ (U, 0)``, and the drag coefficient along ``U`` is
``C = Σ F · Û / (|U| L)`` (force per length per velocity). Directions: tangential
``e_x`` (along the rod), normal ``e_y`` (perpendicular to the rod, parallel to the wall)
and binormal ``e_z`` (towards the wall).

Literature values (slender-body theory near a wall, Katz, Blake & Paveri-Fontana 1975,
as collected by Brennen & Winet 1977), valid for ``a ≪ h ≪ L``::

    C_t = 2πμ / ln(2h/a),  C_n = 4πμ / ln(2h/a),  C_b = 4πμ / (ln(2h/a) − 1)

so ``C_n/C_t = 2`` and ``C_b/C_t = 2 ln(2h/a)/(ln(2h/a) − 1)``; their free-space limit
``C_t = 2πμ / ln(2L/a)`` (the far branch of :func:`flagellum.hydro.rft_coefficients`)
gives ``C_t(h)/C_t(∞) = ln(2L/a)/ln(2h/a)``. The boundary-element values of Ramia et al.
(1993) that the thesis re-plots are not tabulated anywhere we could reach; the thesis
states two of their differences from its own Stokesian-dynamics values (tangential 8 % at
``h = 0.05 L``, binormal 10 % at ``h = 2a``), which are reported as notes.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from flagellum.hydro import mobility_matrix, rft_coefficients

__all__ = ["ROD_HEIGHTS", "ROD_SEGMENTS", "rod_drag_coefficients", "rod_drag_validation",
           "slender_body_wall_ratios"]

#: Spheres of the rod (radius a, spacing 2a: L/a = 2 ROD_SEGMENTS = 100).
ROD_SEGMENTS: int = 50
#: Heights h/L of the table (h = a is 0.01 L, touching; h = 2a is 0.02 L).
ROD_HEIGHTS: tuple[float, ...] = (0.01, 0.02, 0.03, 0.05, 0.075, 0.1, 0.15, 0.2, 0.3, 0.5,
                                  0.75, 1.0, 2.0, 5.0, 10.0)


def _rod(height: float | None, radius: float = 1.0, n: int = ROD_SEGMENTS) -> np.ndarray:
    x = (np.arange(n) + 0.5) * 2.0 * radius - n * radius
    pos = np.zeros((n, 3))
    pos[:, 0] = x
    pos[:, 2] = 0.0 if height is None else height
    return pos


def rod_drag_coefficients(h_over_L: float | None, tensors: str = "swan-brady",
                          segments: int = ROD_SEGMENTS) -> tuple[float, float, float]:
    """Drag coefficients of the rigid rod, per unit length, in units of μ.

    Parameters
    ----------
    h_over_L : float or None
        Height of the rod's axis above the wall over its length, ``>= a/L = 0.01``;
        ``None`` for free space.
    tensors : {"swan-brady", "authors"}
        Which couplings.
    segments : int
        Spheres in the rod (``L/a = 2 segments``); the validation uses 50.

    Returns
    -------
    (C_t, C_n, C_b) : tuple of float
        Tangential (along the rod), normal (across it, parallel to the wall) and binormal
        (towards the wall) drag per unit length per unit velocity, over μ (dimensionless).
    """
    a = 1.0
    mu = 1.0
    n = int(segments)
    length = 2.0 * n * a
    wall = h_over_L is not None
    pos = _rod(None if h_over_L is None else h_over_L * length, a, n)
    m = mobility_matrix(pos, a, mu, wall=wall, tensors=tensors)
    out = []
    for d in range(3):
        u = np.zeros(6 * n)
        u[d::6] = 1.0
        ft = np.linalg.solve(m, u)
        out.append(float(ft[d::6].sum()) / (length * mu))
    return out[0], out[1], out[2]


def slender_body_wall_ratios(h_over_L: float, L_over_a: float = 2.0 * ROD_SEGMENTS
                             ) -> dict[str, float]:
    """Katz et al. (1975) slender-body ratios for a rod parallel to a wall (``a ≪ h ≪ L``).

    Parameters
    ----------
    h_over_L : float
        Height over length.
    L_over_a : float
        Aspect ratio.

    Returns
    -------
    dict
        ``tangential`` (``C_t(h)/C_t(∞) = ln(2L/a)/ln(2h/a)``), ``normal_over_tangential``
        (2) and ``binormal_over_tangential`` (``2 ln(2h/a)/(ln(2h/a) − 1)``).
    """
    lg = math.log(2.0 * h_over_L * L_over_a)
    return {
        "tangential": math.log(2.0 * L_over_a) / lg,
        "normal_over_tangential": 2.0,
        "binormal_over_tangential": 2.0 * lg / (lg - 1.0),
    }


def rod_drag_validation() -> dict[str, Any]:
    """The rod-drag table for both tensor sets, with slender-body and RFT columns.

    Returns
    -------
    dict
        ``rows``: per (tensors, h/L) ``h_over_L``, ``tangential`` (``C_t(h)/C_t(∞)``),
        ``normal_over_tangential``, ``binormal_over_tangential``, the slender-body values
        ``sbt_*`` where ``h/L <= 0.2`` (their range), and the wall-RFT ratios ``rft_*`` of
        :func:`flagellum.hydro.rft_coefficients` (which has one normal coefficient);
        ``summary``: free-space coefficients and the largest authors/correct differences.
    """
    ct_free = {t: rod_drag_coefficients(None, t) for t in ("swan-brady", "authors")}
    a_over_L = 1.0 / (2.0 * ROD_SEGMENTS)
    inv_t_far, _ = rft_coefficients(a_over_L, 1.0, 2.0 * a_over_L, 1.0, height=11.0)
    rows = []
    for tensors in ("swan-brady", "authors"):
        for h in ROD_HEIGHTS:
            ct, cn, cb = rod_drag_coefficients(h, tensors)
            row: dict[str, Any] = {
                "tensors": tensors,
                "h_over_L": h,
                "tangential": ct / ct_free[tensors][0],
                "normal_over_tangential": cn / ct,
                "binormal_over_tangential": cb / ct,
            }
            if h <= 0.2 and h * 2.0 * ROD_SEGMENTS > 1.5:
                for key, value in slender_body_wall_ratios(h).items():
                    row[f"sbt_{key}"] = value
            inv_t, inv_n = rft_coefficients(a_over_L, 1.0, 2.0 * a_over_L, 1.0,
                                            height=max(h, a_over_L))
            row["rft_tangential"] = inv_t_far / inv_t
            row["rft_normal_over_tangential"] = inv_t / inv_n
            rows.append(row)
    half = len(rows) // 2
    diff = {key: max(abs(b[key] / a[key] - 1.0) for a, b in zip(rows[:half], rows[half:],
                                                                  strict=True))
            for key in ("tangential", "normal_over_tangential", "binormal_over_tangential")}
    correct = rows[:half]
    sbt = [row for row in correct if "sbt_tangential" in row]
    return {
        "name": "rod-drag",
        "description": "drag of a rigid rod (50 touching spheres, L/a = 100) translating "
                       "parallel to a wall at height h: tangential over its free-space "
                       "value, normal (parallel to the wall) and binormal (towards it) over "
                       "the tangential one",
        "rows": rows,
        "summary": {
            "free_space": {t: {"C_t": v[0], "C_n": v[1], "C_b": v[2],
                               "normal_over_tangential": v[1] / v[0]}
                           for t, v in ct_free.items()},
            "authors_vs_correct_max_relative_difference": diff,
            "largest_relative_difference_from_slender_body": {
                key: max(abs(row[key] / row[f"sbt_{key}"] - 1.0) for row in sbt)
                for key in ("tangential", "normal_over_tangential",
                            "binormal_over_tangential")
            },
        },
        "notes": [
            "Directions as the issue defines them: normal = across the rod, parallel to the "
            "wall; binormal = towards the wall (the thesis's text swaps the names).",
            "sbt_*: slender-body theory near a wall (Katz, Blake & Paveri-Fontana 1975, "
            "via Brennen & Winet 1977), valid for a ≪ h ≪ L; given for 2a <= h <= 0.2 L.",
            "Ramia et al. (1993) BEM values were not available as numbers; the thesis "
            "reports that its Stokesian-dynamics values fall 8 % below them in the "
            "tangential coefficient at h = 0.05 L and 10 % in the binormal at h = 2a.",
            "rft_*: the wall RFT of flagellum.hydro (Katz coefficients as the reference "
            "code implements them), tangential over its far branch (h/L > 10).",
        ],
    }
