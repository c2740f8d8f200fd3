"""flagellum: elastohydrodynamics of beating flagella.

An internally driven Kirchhoff rod (IDKR) swimming in a viscous fluid, after
Veeraragavan's thesis *Elastohydrodynamic Origins of Flagellar Beat Transitions
in Sperm*, with correct Rotne-Prager-Yamakawa / Swan-Brady hydrodynamics by
default and the published computation available as ``tensors = "authors"``.
"""

__version__ = "0.1.0"
