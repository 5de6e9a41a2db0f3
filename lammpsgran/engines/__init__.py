"""Engines: one interface (:mod:`.base`), one orchestrator (:mod:`.orchestrator`); LAMMPS
(:mod:`.lammps`) and the NumPy reference engine (:mod:`.numpy`).

The registry of engines is :data:`ENGINE_NAMES` and :func:`engine_class`: a name (what
``--engine`` takes and the manifest records) to the class whose attributes are its
capabilities (``runs(integrator)``, ``checkpoint_parts``, ``mpi``; :class:`.base.Engine`).
Adding an engine means its class and one line in :data:`_CLASSES`.
"""

from __future__ import annotations

from lammpsgran.engines.base import Engine, RunResult  # noqa: F401


def _lammps() -> type[Engine]:
    from lammpsgran.engines.lammps.runner import LammpsEngine
    return LammpsEngine


def _numpy() -> type[Engine]:
    from lammpsgran.engines.numpy.engine import NumpyEngine
    return NumpyEngine


#: engine name -> its class, imported when first asked for (the default first)
_CLASSES = {"lammps": _lammps, "numpy": _numpy}

#: what ``--engine`` accepts
ENGINE_NAMES = tuple(_CLASSES)
#: the engine a run uses unless told otherwise
DEFAULT_ENGINE = ENGINE_NAMES[0]


def engine_class(name: str) -> type[Engine]:
    """The class of the engine called ``name``: ask it capabilities (``runs(integrator)``,
    ``mpi``, ``checkpoint_parts``) without making one."""
    try:
        load = _CLASSES[name]
    except (KeyError, TypeError):
        from lammpsgran.errors import InputError
        raise InputError("--engine", name, "must be one of "
                         + ", ".join(repr(n) for n in ENGINE_NAMES)) from None
    return load()


def artifacts() -> tuple[str, ...]:
    """Every engine's own files in a run directory (``Engine.artifacts``): what replacing a
    run there clears besides the run directory's own files, whichever engine wrote it."""
    return tuple(a for name in ENGINE_NAMES for a in engine_class(name).artifacts)


def engine_for(name: str, nprocs: int = 1) -> Engine:
    """The engine called ``name`` on ``nprocs`` MPI ranks (more than one only where the
    engine has ``mpi``)."""
    cls = engine_class(name)
    if nprocs != 1 and not cls.mpi:
        from lammpsgran.errors import InputError
        mpi = [e for e in ENGINE_NAMES if engine_class(e).mpi]
        raise InputError("--np", nprocs, f"the {cls.label or cls.name} runs on one process; "
                         "give --np 1" + (f" or --engine {' or '.join(mpi)}" if mpi else ""))
    return cls.make(nprocs)


def check_integrator(engine: str, integrator: str) -> str:
    """``integrator`` if ``engine`` runs it, else a
    :class:`~lammpsgran.errors.SceneError` naming the engines that do (raised before
    anything is planned or run)."""
    from lammpsgran import integrators
    from lammpsgran.errors import SceneError
    cls = engine_class(engine)
    integrators.integrator(integrator)         # unknown: lists the registered ones
    if cls.runs(integrator):
        return integrator
    mine = [n for n in integrators.names() if cls.runs(n)]
    others = [e for e in ENGINE_NAMES if engine_class(e).runs(integrator)]
    raise SceneError("run.integrator", integrator,
                     f"{cls.label or cls.name} runs only {', '.join(repr(n) for n in mine)}; "
                     + (f"{integrator!r} runs on --engine {' or '.join(others)}" if others
                        else "no engine runs it"))
