"""The one engine interface: ``Engine.run(plan, rundir, progress) -> RunResult``.

Three engines implement it: LAMMPS in-process (:class:`~lammpsgran.engines.lammps.runner.LammpsInProcess`),
LAMMPS under ``mpiexec`` (:class:`~lammpsgran.engines.lammps.runner.LammpsMPI`) and the NumPy
reference engine (:class:`~lammpsgran.engines.numpy.engine.NumpyEngine`).  An engine writes its
own inputs into the run directory (:meth:`Engine.write_inputs`: LAMMPS its deck ``in.lammps``
and the ``atoms.data`` it reads; the NumPy engine nothing, it runs the plan itself) beside
the resolved scene the orchestrator writes (:mod:`lammpsgran.engines.orchestrator`), writes
the dumps there, and reports how the run ended; it never raises for a run that went unstable
or that LAMMPS refused -- those are results, with the files written so far kept.

Two more things the orchestrator hands an engine before ``run``: ``checkpoint_every`` (steps
between periodic checkpoints, 0 none; ``write_final_checkpoint`` whether to save the end
state) and ``resume_from`` (a :class:`~lammpsgran.rundir.checkpoint.Checkpoint` to continue
from, the outputs already cut back to it).  And one thing every engine watches: :data:`STOP`,
set by SIGINT/SIGTERM while :func:`stop_on_signals` is active; an engine that sees it
finishes the step it is in, flushes its files and returns ``status = "interrupted"``.
"""

from __future__ import annotations

import signal
import threading
from abc import ABC, abstractmethod
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

#: how a run can end
STATUSES = ("ok", "unstable", "error", "interrupted")

Progress = Callable[[int], None]   # called with the last completed step


@dataclass
class RunResult:
    """How a run ended.  ``timings`` [s]: ``setup_time``, ``run_time`` (the step loop, with
    its dumps), ``settle_time`` (the settling stage, when one ran; not in ``setup_time``) and
    whatever else the engine measured; ``versions``: what ran it."""

    status: str
    message: str = ""
    steps_done: int | None = None
    timings: dict = field(default_factory=dict)
    versions: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.status not in STATUSES:
            raise ValueError(f"status = {self.status!r}: must be one of {', '.join(STATUSES)}")


class Stop:
    """A stop request from a signal: ``signum`` is None until SIGINT or SIGTERM arrives.
    ``forward`` callables (e.g. "signal mpiexec's process group") run from the handler."""

    def __init__(self):
        self.signum: int | None = None
        self.forward: list[Callable[[int], None]] = []

    @property
    def requested(self) -> bool:
        """True once SIGINT or SIGTERM arrived (the engines stop at the next step)."""
        return self.signum is not None

    @property
    def name(self) -> str | None:
        """The signal's name (``"SIGINT"``, ``"SIGTERM"``), or None before one arrived."""
        return None if self.signum is None else signal.Signals(self.signum).name

    def request(self, signum: int) -> None:
        """Record signal ``signum`` and run the ``forward`` callables (the signal handler
        calls it)."""
        # never raise here: in-process LAMMPS runs this handler inside its callback, whose
        # wrapper would swallow the exception (and print a traceback)
        self.signum = signum
        for f in list(self.forward):
            f(signum)

    def reset(self) -> None:
        """Forget the request and the forwards (before the next run)."""
        self.signum = None
        self.forward.clear()


#: the one stop request every engine polls (between steps, or in LAMMPS's callback)
STOP = Stop()


@contextmanager
def stop_on_signals():
    """While active, SIGINT and SIGTERM set :data:`STOP` instead of raising
    ``KeyboardInterrupt`` (which LAMMPS's callback wrapper would swallow) or killing the
    process; the previous handlers come back afterwards.  Outside the main thread signals
    cannot be caught and this does nothing."""
    STOP.reset()
    if threading.current_thread() is not threading.main_thread():
        yield STOP
        return
    old = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    for s in old:
        signal.signal(s, lambda signum, _frame: STOP.request(signum))
    try:
        yield STOP
    finally:
        for s, h in old.items():
            signal.signal(s, h)


class Engine(ABC):
    """A way to run a :class:`~lammpsgran.plan.Plan` into a run directory.

    Its *capabilities* are class attributes and class methods, so code asks them of the
    engine class (:func:`lammpsgran.engines.engine_class`) without a run: which integrators
    it runs (:meth:`runs`), which checkpoints it writes (:attr:`checkpoint_parts`), whether
    it runs on several MPI ranks (:attr:`mpi`).  Nothing outside this package compares an
    engine's name."""

    #: what the manifest records as ``engine`` (and ``--engine`` takes)
    name: str = ""
    #: one line for ``--help`` and error messages
    label: str = ""
    #: whether it runs on several MPI ranks (``--np N > 1``)
    mpi: bool = False
    #: the parts of a checkpoint it writes and resumes (files ``<part>.<step>[.<ext>]`` of
    #: ``checkpoint/``, :func:`lammpsgran.rundir.checkpoint.list_checkpoints`)
    checkpoint_parts: tuple[str, ...] = ()
    #: the files it writes into a run directory besides the run directory's own (its inputs,
    #: its log): cleared when a run there is replaced
    artifacts: tuple[str, ...] = ()
    #: whether it runs a law through a pair style of lammpsgran's plugin library,
    #: so that a plugin that could not be built means the law's stock fallback
    #: (:mod:`lammpsgran.engines.lammps.styles`)
    loads_plugins: bool = False
    #: whether ``thermo.csv``'s last row ends with its newline when the run stops (LAMMPS's
    #: ``fix print``, reopened on resume, completes the row it left open)
    thermo_final_newline: bool = True
    #: MPI ranks (1 for in-process engines)
    nprocs: int = 1
    #: steps between periodic checkpoints (0: none), and whether the end state is saved
    checkpoint_every: int = 0
    write_final_checkpoint: bool = False
    #: a checkpoint to continue from (the orchestrator has cut the outputs back to it)
    resume_from = None

    @abstractmethod
    def run(self, plan, rundir: Path, progress: Progress | None = None) -> RunResult:
        """Run ``plan`` in ``rundir`` (which holds what :meth:`write_inputs` wrote); report
        how it ended."""

    @classmethod
    def write_inputs(cls, plan, rundir: Path) -> list[str]:
        """Write what this engine reads besides the plan into ``rundir`` (LAMMPS: the deck and
        its data file); returns the names written ([] for none)."""
        return []

    @classmethod
    def laws_run(cls, plan) -> tuple:
        """The laws this engine integrates for ``plan`` (the grains', the walls'; None: the
        grains'): the plan's, unless the engine must run a stand-in (LAMMPS without
        lammpsgran's plugin).  The manifest records them (``law_run``)."""
        return plan.law, plan.wall_law

    @classmethod
    def runs_law(cls, law) -> bool:
        """Whether this engine runs ``law`` (a law LAMMPS has no rendering of runs on the
        NumPy engine only); :meth:`check_law` says why not."""
        return True

    @classmethod
    def check_law(cls, law) -> None:
        """Raise the input error that says why this engine cannot run ``law`` (nothing when
        it can)."""

    @classmethod
    def make(cls, nprocs: int = 1) -> "Engine":
        """An engine of this kind on ``nprocs`` ranks (:func:`lammpsgran.engines.engine_for`
        checked that it may have more than one)."""
        return cls()

    @classmethod
    def runs(cls, integrator: str) -> bool:
        """Whether this engine runs ``run.integrator = integrator`` (a registered name)."""
        raise NotImplementedError

    def can_resume(self, checkpoint) -> bool:
        """Whether ``checkpoint``'s files are complete and readable by this engine (a run
        killed while writing one leaves it cut short; the one before is used then)."""
        return True

    def __repr__(self) -> str:
        return f"{type(self).__name__}(nprocs={self.nprocs})"

