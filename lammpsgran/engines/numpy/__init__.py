"""The NumPy reference engine: an independent, readable second implementation.

``cells`` finds the pairs (linked cells with a skin), the contact laws apply their forces as
pure functions of per-contact arrays (:meth:`lammpsgran.laws.base.ContactLaw.pair_force`),
``integrate`` steps a small state in LAMMPS's order, ``engine.simulate`` runs a System and
writes the same run directory as the LAMMPS engine.
"""

from lammpsgran.engines.numpy.engine import simulate
from lammpsgran.engines.numpy import cells
from lammpsgran.engines.numpy import integrate

__all__ = ["simulate", "cells", "integrate"]
