"""Hydrodynamic mobilities of a discretised filament.

Models
------
* Rotne-Prager-Yamakawa spheres at the force-torque level (:func:`mobility_matrix`,
  :class:`RPY`), free space or above a no-slip wall at ``z = 0`` with the Swan & Brady (2007)
  image terms. ``tensors="swan-brady"`` (default) gives the correct, symmetric tensors with
  the overlap-corrected form for spheres closer than 2a; ``tensors="authors"`` reproduces
  the published computation (see ``docs/hydrodynamics.md``).
* Resistive force theory as the reference implements it (:func:`rft_mobility_matrix`,
  :class:`RFT`).

All matrices are (6N, 6N) and particle-major: rows ``(v_x, v_y, v_z, ω_x, ω_y, ω_z)`` of
segment 1, then segment 2, ...; columns the forces and torques in the same order.
"""

from flagellum.hydro.base import Hydrodynamics
from flagellum.hydro.models import RFT, RPY, make_hydrodynamics
from flagellum.hydro.rft import rft_coefficients, rft_mobility_matrix
from flagellum.hydro.rpy import mobility_matrix

__all__ = [
    "RFT",
    "RPY",
    "Hydrodynamics",
    "make_hydrodynamics",
    "mobility_matrix",
    "rft_coefficients",
    "rft_mobility_matrix",
]
