"""The shearable, self-regulated flagellum of thesis chapter 8 (see ``docs/reports/cosserat.md``).

:mod:`flagellum.rod.cosserat` holds the discrete rod (geometry, shear, internal forces,
sliding); :mod:`flagellum.cosserat.axoneme` the PID sliding control of eq. 8.15;
:mod:`flagellum.cosserat.solver` the implicit step (eqs. 8.25–8.29).
"""

from flagellum.cosserat.axoneme import SlidingControl
from flagellum.cosserat.solver import CosseratResidual, CosseratState, CosseratStepper

__all__ = ["CosseratResidual", "CosseratState", "CosseratStepper", "SlidingControl"]
