"""Experiments that run engines: parameter sweeps and seed ensembles (:mod:`.sweep`).

Import-light on purpose: ``import lammpsgran.studies`` loads nothing; Dask, pandas and
matplotlib load inside the functions that use them.
"""
