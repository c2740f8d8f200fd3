"""The discrete internally driven Kirchhoff rod: kinematics, internal forces and moments."""

from flagellum.rod.kirchhoff import (
    RodParameters,
    joint_strains,
    place_segments,
    segment_forces,
)

__all__ = ["RodParameters", "joint_strains", "place_segments", "segment_forces"]
