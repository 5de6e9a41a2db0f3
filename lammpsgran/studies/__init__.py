"""Research built on the library: studies that run engines over designs of scenes and return
their results as numbers (the Couette study, :mod:`.couette`); their pages are
:mod:`lammpsgran.report`'s views of those numbers.  The machinery they use lives below:
sweeps (:mod:`lammpsgran.sweep`), the engines' cross-check (:mod:`lammpsgran.verify`) and
the timestep rules' evidence (:mod:`lammpsgran.timestep.evidence`).

Import-light on purpose: ``import lammpsgran.studies`` loads nothing; Dask, pandas and
matplotlib load inside the functions that use them.
"""
