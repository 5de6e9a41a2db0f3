"""Observables over a run directory (either engine): profiles, energy, rotation, stability.

Analyses follow the freud pattern: ``Analysis(...).compute(run)`` returns ``self`` and results
are properties; reading one before ``compute`` says what to call.
"""

from lammpsgran.analysis.base import Analysis, NotComputedError  # noqa: F401
from lammpsgran.analysis.profiles import AzimuthalProfile  # noqa: F401
from lammpsgran.analysis.energy import EnergySeries  # noqa: F401
