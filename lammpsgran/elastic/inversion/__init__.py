"""Photoelastic force inversion: contact forces from a polariscope image, scored against the
true forces of a run.

Modules: :mod:`.model` (the forward model, linear in the contact forces, and its analytic
Jacobian), :mod:`.candidates` (contacts from the neighbour distance), :mod:`.fit` (the per-disk
and global least-squares fits, :func:`invert`), :mod:`.frames` (a run frame rendered for
inversion, with its true forces), :mod:`.degrade` (what a real image adds: noise,
quantisation, blur, geometry errors), :mod:`.score` (errors against the truth),
:mod:`.image` (an experimenter's image and disk table).  scipy is imported inside the
functions that use it.
"""

from lammpsgran.elastic.inversion.candidates import Candidates, find_candidates  # noqa: F401
from lammpsgran.elastic.inversion.fit import (DEFAULT_METHOD, METHODS, Interrupted,  # noqa: F401
                                              Inversion, invert)

__all__ = ["Candidates", "find_candidates", "invert", "Inversion", "Interrupted", "METHODS",
           "DEFAULT_METHOD"]
