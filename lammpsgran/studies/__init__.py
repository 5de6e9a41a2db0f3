"""Experiments that run engines: the engine cross-check, timestep stability, the
speed/accuracy trade-off, the comparison page, parameter sweeps and seed ensembles
(:mod:`.sweep`) and the Couette study (:mod:`.couette_study`).

Import-light on purpose: ``import lammpsgran.studies`` loads nothing; Dask, pandas and
matplotlib load inside the functions that use them.
"""
