"""Observables over a run directory (either engine): energy, profiles, coarse-grained
fields, Couette profiles, the contact network, G^2, and the stability diagnostics of one run
(:mod:`lammpsgran.analysis.stability`: stable, inaccurate or unstable, from its energy series).

Every analysis follows MDAnalysis (:class:`~.base.Analysis`, one base): construct with the
run (a Run or a path) and parameters, ``.run(start=, stop=, step=, frames=, verbose=)`` (or
``t_start=``/``t_stop=`` in seconds) loops over the frames and returns ``self``; results are
in ``.results`` (an ``MDAnalysis.analysis.results.Results``) with ``<name>_err`` block errors
and ``units``; ``.plot(path_or_ax)``.  ``run_analyses([a, b, ...], t_start=...)`` drives
several through one pass.  Reading results before running says what to call.
``summary.summarize(rundir)`` gives one sweep-table row; ``collision.collision_summary`` a
collision scene's first collision against the exact law.
"""

from .errors import AnalysisInputError, NotComputedError  # noqa: F401
from .base import Analysis  # noqa: F401
from .frames import run_analyses, run_windows  # noqa: F401
from .profiles import AzimuthalProfile  # noqa: F401
from .energy import EnergySeries  # noqa: F401
from .fields import CoarseGrainedFields  # noqa: F401
from .couette import CouetteProfiles  # noqa: F401
from .network import ContactNetwork  # noqa: F401
from .gsquared import GSquared  # noqa: F401
from .summary import summarize  # noqa: F401
