"""The one engine interface: ``Engine.run(plan, rundir, progress) -> RunResult``.

Three engines implement it: LAMMPS in-process (:class:`~lammpsgran.engines.lammps.LammpsInProcess`),
LAMMPS under ``mpiexec`` (:class:`~lammpsgran.engines.lammps.LammpsMPI`) and the NumPy
reference engine (:class:`~lammpsgran.engines.numpy.engine.NumpyEngine`).  An engine finds the
deck (``in.lammps``) and the resolved scene already written in ``rundir`` by the orchestrator
(:mod:`lammpsgran.engines.orchestrator`), writes the dumps there, and reports how the run
ended; it never raises for a run that went unstable or that LAMMPS refused -- those are
results, with the files written so far kept.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

#: how a run can end
STATUSES = ("ok", "unstable", "error", "interrupted")

Progress = Callable[[int], None]   # called with the last completed step


@dataclass
class RunResult:
    """How a run ended.  ``timings`` [s]: ``setup_time``, ``run_time`` (the step loop, with
    its dumps) and whatever else the engine measured; ``versions``: what ran it."""

    status: str
    message: str = ""
    steps_done: int | None = None
    timings: dict = field(default_factory=dict)
    versions: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.status not in STATUSES:
            raise ValueError(f"status = {self.status!r}: must be one of {', '.join(STATUSES)}")


class Engine(ABC):
    """A way to run a :class:`~lammpsgran.plan.Plan` into a run directory."""

    #: what the manifest records as ``engine``
    name: str = ""
    #: MPI ranks (1 for in-process engines)
    nprocs: int = 1

    @abstractmethod
    def run(self, plan, rundir: Path, progress: Progress | None = None) -> RunResult:
        """Run ``plan`` in ``rundir`` (which holds ``in.lammps``); report how it ended."""

    def __repr__(self) -> str:
        return f"{type(self).__name__}(nprocs={self.nprocs})"


ENGINE_NAMES = ("lammps", "numpy")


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
