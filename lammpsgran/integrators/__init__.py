"""Time integrators, one file each, looked up by their ``run.integrator`` name.

Each file holds one :class:`~lammpsgran.integrators.base.Integrator` subclass with
everything about its scheme: the linear stability bound and its formula, the one-step map's
spectral radius, the one-dimensional collision step ``dt = "auto"`` integrates, the NumPy
engine's step.  Which ones LAMMPS runs natively is the LAMMPS engine's to say
(:data:`lammpsgran.engines.lammps.deck.NATIVE_INTEGRATORS`: velocity Verlet).

==========================  ======================================  =====================
``run.integrator``          scheme                                  bound (undamped)
==========================  ======================================  =====================
``velocity-verlet``         LAMMPS's ``fix nve/sphere`` (default)   ``2/w``
``leapfrog``                seed eq. 4-7, velocities at half steps  ``2/w``
``midpoint``                seed eq. 24-26, three-level leapfrog    ``1/w``; none if damped
``predictor-corrector``     velocity Verlet, dashpot second order   ``2/w``
==========================  ======================================  =====================

Adding one means its own file and one line below (the README shows a worked example); the
scene schema's allowed values, ``engine.runs(name)``, the stability bound and ``dt =
"auto"`` then know it.  Measure its bound with ``lammpsgran stability SCENE --engine numpy
--set run.integrator=NAME``.
"""

from __future__ import annotations

from lammpsgran.integrators.base import Integrator
from lammpsgran.integrators.leapfrog import Leapfrog
from lammpsgran.integrators.midpoint import Midpoint
from lammpsgran.integrators.predictor_corrector import PredictorCorrector
from lammpsgran.integrators.verlet import VelocityVerlet

#: ``run.integrator`` name -> class, in the order error messages list them (the default first)
REGISTRY: dict[str, type[Integrator]] = {}

#: the default ``run.integrator``: the scheme LAMMPS runs
DEFAULT = VelocityVerlet.name


def register(cls: type[Integrator]) -> type[Integrator]:
    """Add ``cls`` under ``cls.name`` (usable as a class decorator); returns it."""
    if not cls.name:
        raise ValueError(f"{cls.__name__}.name is empty: an integrator needs its "
                         "run.integrator name")
    REGISTRY[cls.name] = cls
    return cls


def unregister(name: str) -> None:
    """Remove ``name`` (a test's own integrator); the built-in ones stay."""
    REGISTRY.pop(name, None)


for _cls in (VelocityVerlet, Leapfrog, Midpoint, PredictorCorrector):   # the registry line
    register(_cls)


def names() -> tuple[str, ...]:
    """Every registered ``run.integrator`` value."""
    return tuple(REGISTRY)


def integrator(name: str) -> type[Integrator]:
    """The class registered as ``name``; an unknown name raises
    :class:`~lammpsgran.errors.InputError` listing the allowed ones."""
    try:
        return REGISTRY[name]
    except (KeyError, TypeError):
        from lammpsgran.errors import InputError
        raise InputError("run.integrator", name, "must be one of "
                         + ", ".join(repr(n) for n in REGISTRY)) from None


__all__ = ["DEFAULT", "Integrator", "REGISTRY", "integrator", "names",
           "register", "unregister"]
