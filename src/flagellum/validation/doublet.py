"""The twisted doublet above a wall (Swan & Brady 2007; thesis appendix 10.1, fig. 10.3).

Two spheres of radius ``a`` at height ``h`` above the wall ``z = 0``, centres
``(∓r/2, 0, h)``, carry torques ``±T e_x`` along their line of centres (sphere 1 ``+T``,
sphere 2 ``-T``) and no forces. In free space each sphere only spins about ``e_x`` (the
couplings ``M^tr`` of a torque along the line of centres vanish by symmetry); above a wall
each sphere also translates along ``±e_y``, so the doublet turns about ``e_z`` at
``Ω = (U_y,2 − U_y,1)/r = 2U_y/r``. We report ``8πμa³Ω/T`` at the force–torque level
(no stresslet, no lubrication), from :func:`flagellum.hydro.mobility_matrix`.

Known answers used by the tests: ``Ω = 0`` in free space (symmetry); ``Ω → 0`` as
``h → ∞``; and for ``r → ∞`` the pair terms vanish and
``8πμa³Ω/T → a⁵/(4 h⁴ r)``, twice the single-sphere wall coupling
``a²/(64πμh⁴)`` (Goldman, Cox & Brenner 1967: ``(3/32)(a/h)⁴/(6πμa²)``) over ``r``.

Reference: no published numbers of Swan & Brady's curve were available, so the rows at
``r/a`` in :data:`flagellum.validation.multiblob.REFERENCE_SEPARATIONS` and ``h/a`` in
:data:`~flagellum.validation.multiblob.REFERENCE_HEIGHTS` carry a converged rigid-multiblob
value (:mod:`flagellum.validation.multiblob`, 642 blobs a sphere), shipped in
:mod:`flagellum.validation._doublet_reference` (regenerating it takes about a minute of CPU).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from flagellum.hydro import mobility_matrix
from flagellum.validation._doublet_reference import LEVELS as _REFERENCE_LEVELS
from flagellum.validation._doublet_reference import TABLE as _REFERENCE_TABLE
from flagellum.validation._doublet_reference import TRANSLATION_RESIDUAL as _RESIDUAL

__all__ = ["CASES", "DOUBLET_HEIGHTS", "DOUBLET_SEPARATIONS", "REFERENCE_METHOD",
           "doublet_reference", "doublet_rotation_rate", "doublet_validation"]

#: How the reference values were computed (the ``reference_method`` of the rows).
REFERENCE_METHOD = ("rigid multiblob (Usabiaga, Delmotte & Donev): icosphere shells of 642 "
                    "RPY blobs with the Swan-Brady wall, blob radius half the blob spacing, "
                    "rotational radius calibrated to a in free space; error = change from "
                    "162 blobs, at least the 0.13 % translational calibration residual")

#: Heights h/a of the table (from just above 1, the spheres touching the wall, to 10).
DOUBLET_HEIGHTS: tuple[float, ...] = (1.001, 1.05, 1.1, 1.2, 1.3, 1.5, 1.75, 2.0, 2.5, 3.0,
                                      4.0, 5.0, 7.0, 10.0)
#: (tensors, radius) of the table: both couplings on the thesis filament's a = 0.01, and the
#: authors' also on a = 1, where their a-dependent mistake hides (only the sign is wrong).
CASES: tuple[tuple[str, float], ...] = (("swan-brady", 0.01), ("authors", 0.01),
                                        ("authors", 1.0))
#: Separations r/a of the table (2 = touching spheres).
DOUBLET_SEPARATIONS: tuple[float, ...] = (2.0, 2.3, 3.0, 4.0, 6.0, 8.0, 12.0)


def doublet_rotation_rate(h_over_a: float, r_over_a: float, *, tensors: str = "swan-brady",
                          wall: bool = True, radius: float = 0.01) -> float:
    """Normalised rotation rate ``8πμa³Ω/T`` of the twisted doublet.

    Parameters
    ----------
    h_over_a : float
        Height of both centres above the wall over the radius, ``>= 1``.
    r_over_a : float
        Centre-to-centre separation over the radius, ``> 0``.
    tensors : {"swan-brady", "authors"}
        Which couplings (see ``docs/hydrodynamics.md``).
    wall : bool
        ``False``: the same two spheres in free space (the rate is then zero).
    radius : float
        Sphere radius a (length); default the thesis filament's 0.01. The correct rate
        does not depend on it; the authors' does (their couplings mix ``a`` and ``a²``).

    Returns
    -------
    float
        ``8πμa³Ω/T`` (dimensionless); positive when the doublet turns in the sense of
        ``+e_z`` with sphere 1 (at ``x = -r/2``) twisted by ``+T e_x``.
    """
    a = float(radius)
    mu = 1.0
    r = float(r_over_a) * a
    pos = np.array([[-0.5 * r, 0.0, h_over_a * a], [0.5 * r, 0.0, h_over_a * a]])
    m = mobility_matrix(pos, a, mu, wall=wall, tensors=tensors)
    ft = np.zeros(12)
    ft[3] = 1.0  # T on sphere 1 along +x
    ft[9] = -1.0  # T on sphere 2 along -x
    v = m @ ft
    omega = (v[7] - v[1]) / r
    return float(8.0 * np.pi * mu * a**3 * omega)


def doublet_reference(h_over_a: float, r_over_a: float) -> tuple[float, float] | None:
    """The shipped multiblob reference of ``8πμa³Ω/T`` and its error estimate.

    Parameters
    ----------
    h_over_a, r_over_a : float
        A point of the reference table (exact match).

    Returns
    -------
    (rate, error) or None
        The finest level's rate (642 blobs a sphere) and its error estimate
        ``max(|rate − rate at 162 blobs|, ε |rate|)``, ``ε = 0.13 %`` the 642-blob shell's
        translational calibration residual; ``None`` where no reference was computed
        (``r = 2a``, ``r ≥ 8a``, ``h < 1.1a``).
    """
    values = _REFERENCE_TABLE.get((float(r_over_a), float(h_over_a)))
    if values is None or values[-1] is None or values[-2] is None:
        return None
    rate = float(values[-1])
    return rate, max(abs(rate - float(values[-2])), _RESIDUAL * abs(rate))


def _reference_summary(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Relative difference of the correct F-T rate from the reference, per r/a and h/a."""
    mine = [row for row in rows if row["tensors"] == "swan-brady" and row["radius"] == 0.01
            and row["reference_rotation_rate"] is not None]
    diff: dict[str, dict[str, float]] = {}
    for row in mine:
        ref = row["reference_rotation_rate"]
        diff.setdefault(f"r{row['r_over_a']:g}", {})[f"h{row['h_over_a']:g}"] = (
            (row["rotation_rate"] - ref) / ref)
    return {
        "blobs_per_sphere": [10 * 4**level + 2 for level in _REFERENCE_LEVELS],
        "points": len(mine),
        "largest_relative_error_estimate": max(row["reference_error"]
                                               / abs(row["reference_rotation_rate"])
                                               for row in mine),
        "relative_difference_ft_minus_reference": diff,
    }


def doublet_validation() -> dict[str, Any]:
    """The doublet table for both tensor sets, with its summary.

    Returns
    -------
    dict
        ``rows``: one per (tensors, radius, r/a, h/a) of :data:`CASES` with ``h_over_a``,
        ``r_over_a``, ``rotation_rate`` (``8πμa³Ω/T``), ``free_space_rotation_rate``
        (0 expected), and ``reference_rotation_rate``, ``reference_error``,
        ``reference_method`` (the multiblob reference, :func:`doublet_reference`; ``None``
        where not computed); ``summary``: per case the largest ``|rate|`` and where, and
        the height below which ``|rate| > 0.01`` at ``r = 2a``; ``multiblob_reference``:
        the correct F-T rate's relative difference from the reference at each point.
    """
    rows = []
    for tensors, radius in CASES:
        for r in DOUBLET_SEPARATIONS:
            for h in DOUBLET_HEIGHTS:
                ref = doublet_reference(h, r)
                rows.append({
                    "tensors": tensors,
                    "radius": radius,
                    "h_over_a": h,
                    "r_over_a": r,
                    "rotation_rate": doublet_rotation_rate(h, r, tensors=tensors,
                                                           radius=radius),
                    "free_space_rotation_rate": doublet_rotation_rate(
                        h, r, tensors=tensors, wall=False, radius=radius),
                    "reference_rotation_rate": None if ref is None else ref[0],
                    "reference_error": None if ref is None else ref[1],
                    "reference_method": None if ref is None else REFERENCE_METHOD,
                })
    summary: dict[str, Any] = {}
    for tensors, radius in CASES:
        mine = [row for row in rows if row["tensors"] == tensors and row["radius"] == radius]
        peak = max(mine, key=lambda row: abs(row["rotation_rate"]))
        touching = [row for row in mine if row["r_over_a"] == 2.0
                    and abs(row["rotation_rate"]) > 0.01]
        summary[f"{tensors}_a{radius:g}"] = {
            "peak_rotation_rate": peak["rotation_rate"],
            "peak_at_h_over_a": peak["h_over_a"],
            "peak_at_r_over_a": peak["r_over_a"],
            "rate_above_0.01_below_h_over_a_at_r_2a": max(row["h_over_a"] for row in touching)
            if touching else None,
            "max_abs_free_space_rate": max(abs(row["free_space_rotation_rate"]) for row in mine),
        }
    summary["multiblob_reference"] = _reference_summary(rows)
    return {
        "name": "doublet",
        "description": "rotation rate 8πμa³Ω/T of two spheres twisted by opposite torques "
                       "along their line of centres, at height h above a wall, separation r "
                       "(force–torque level, no stresslet or lubrication)",
        "rows": rows,
        "summary": summary,
        "notes": [
            "Swan & Brady (2007) publish this curve (with stresslet and lubrication) only as "
            "a figure (thesis fig. 10.2); no table was available, so the tests check the "
            "exact limits instead: zero in free space, zero as h → ∞, and a⁵/(4h⁴r) as "
            "r → ∞ (the single-sphere coupling of Goldman, Cox & Brenner 1967).",
            "Thesis fig. 10.3 (F-T): the rate saturates at about 0.11 close to the wall. "
            "The correct rate does not depend on a. The authors' does (their couplings mix a "
            "and a²): on a = 1 only its sign is wrong (peak -0.108, the thesis's 'about "
            "0.11' in size), on the filament's a = 0.01 it is more than 1000 times too "
            "large.",
            "The stresslet level is not implemented.",
            "reference_rotation_rate: rigid multiblob spheres (642 blobs each, "
            "flagellum.validation.multiblob), shipped as a table; at r/a 2.3-6, h/a "
            "1.1-10 (r = 2a excluded: the shells' facing blobs overlap). It includes the "
            "stresslets and all higher multipoles, which the F-T level lacks "
            "(docs/reports/wall.md).",
        ],
    }
