"""Experiments that run engines: the engine cross-check, timestep stability, the
speed/accuracy trade-off and the comparison page."""
