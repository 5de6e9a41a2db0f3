"""The Couette study of Howell, Behringer & Veje (PRL 82, 5241 (1999); Veje, Howell &
Behringer, PRE 59, 739 (1999)): the jamming transition of a sheared 2D Couette cell, against
friction, wheel speed and the experiment's own cell.

* :mod:`.design` -- the study's options, declared once, and the groups (sweeps) they make;
* :mod:`.runs` -- submission, continuation of runs not steady, resumption, on Dask;
* :mod:`.analysis` -- what the study measures in one run (on a worker);
* :mod:`.results` -- the study's results computed from the runs' analyses: replica means,
  the transition by one criterion with its bracket and interval, fits with their chi^2,
  the rate exponents, the regimes, the verdicts (``study.json``).

The page (:mod:`lammpsgran.report.couette_study_report`) is a view of :mod:`.results`::

    from lammpsgran.studies.couette import results
    r = results.load("couette-study")          # study.json of a finished study
    for row in r["phi_c_vs_mu"]:
        print(row["mu"], row["phi_c"], row["interval"], row["bracket"])
"""

from .design import (OPTIONS, Group, StudyOptionError, StudySpec, define,  # noqa: F401
                     describe_plan)
