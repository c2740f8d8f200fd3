"""Linear out-of-plane stability of planar beats: monodromy, Floquet multipliers (chapter 5)."""

from flagellum.stability.floquet import FloquetSpectrum, Monodromy, floquet_spectrum, monodromy
from flagellum.stability.linear import OutOfPlaneOperator, rigid_modes, strain_perturbation
from flagellum.stability.point import stability_point, thesis_perturbation

__all__ = [
    "FloquetSpectrum",
    "Monodromy",
    "OutOfPlaneOperator",
    "floquet_spectrum",
    "monodromy",
    "rigid_modes",
    "stability_point",
    "strain_perturbation",
    "thesis_perturbation",
]
