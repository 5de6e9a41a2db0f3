"""The NumPy reference engine: an independent, readable second implementation.

``cells`` finds the pairs (linked cells with a skin), ``forces`` holds the contact laws as
pure functions of per-contact arrays, ``integrate`` steps a small state in LAMMPS's order,
``engine.simulate`` runs a System and writes the same run directory as the LAMMPS engine.
"""

from lammpsgran.engines.numpy.engine import simulate
from lammpsgran.engines.numpy import cells
from lammpsgran.engines.numpy import forces
from lammpsgran.engines.numpy import integrate

__all__ = ["simulate", "cells", "forces", "integrate"]
