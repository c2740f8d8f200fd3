"""The rod restricted to the plane of its beat (thesis section 5.3): planar base states."""

from flagellum.planar.model import PlanarRod, PlanarState, planar_rod
from flagellum.planar.orbit import PeriodicOrbit, periodic_orbit

__all__ = ["PeriodicOrbit", "PlanarRod", "PlanarState", "periodic_orbit", "planar_rod"]
