"""Engines: one interface, one orchestrator (:mod:`.orchestrator`); LAMMPS (:mod:`.lammps`)
and the NumPy reference engine (:mod:`.numpy`)."""
