"""Engines: one interface (:mod:`.base`), one orchestrator (:mod:`.orchestrator`); LAMMPS
(:mod:`.lammps`) and the NumPy reference engine (:mod:`.numpy`)."""

from __future__ import annotations

from lammpsgran.engines.base import ENGINE_NAMES, Engine, RunResult  # noqa: F401


def engine_for(name: str, nprocs: int = 1) -> Engine:
    """The engine called ``name`` ("lammps" or "numpy") on ``nprocs`` MPI ranks."""
    if name == "lammps":
        from lammpsgran.engines.lammps.runner import LammpsInProcess, LammpsMPI
        return LammpsInProcess() if nprocs == 1 else LammpsMPI(nprocs)
    if name == "numpy":
        if nprocs != 1:
            raise ValueError(f"--np = {nprocs}: the NumPy engine runs on one process; "
                             "give --np 1 or --engine lammps")
        from lammpsgran.engines.numpy.engine import NumpyEngine
        return NumpyEngine()
    raise ValueError(f"engine = {name!r}: must be one of {', '.join(ENGINE_NAMES)}")
