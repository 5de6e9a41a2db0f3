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
