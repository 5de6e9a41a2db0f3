"""The NumPy engine's time integrators, one module each, selected by ``run.integrator``.

Every integrator is an object with ``setup(state, model)`` (the step-0 forces) and
``step(state, model, energy=False) -> state``, and ``saved() -> dict`` / ``restore(state,
data)``: the arrays of its own state beyond the engine's (a checkpoint holds them, so that a
resumed run continues bit for bit); the force evaluation, the neighbour list, the
wheel and the walls are the engine's (:mod:`lammpsgran.engines.numpy.integrate`).  The
stability bound of each is derived in :mod:`lammpsgran.timestep` (``*_bound``) and measured
with ``lammpsgran stability SCENE --engine numpy --set run.integrator=NAME``.

==========================  ======================================  =====================
``run.integrator``          scheme                                  bound (undamped)
==========================  ======================================  =====================
``velocity-verlet``         LAMMPS's ``fix nve/sphere`` (default)   ``2/w``
``leapfrog``                seed eq. 4-7, velocities at half steps  ``2/w``
``midpoint``                seed eq. 24-26, three-level leapfrog    ``1/w``; none if damped
``predictor-corrector``     velocity Verlet, dashpot second order   ``2/w``
==========================  ======================================  =====================
"""

from __future__ import annotations

from lammpsgran.timestep import INTEGRATORS, check_integrator


def make_integrator(name: str):
    """A fresh integrator object for ``run.integrator = name`` (it may keep per-run state)."""
    check_integrator(name)
    if name == "velocity-verlet":
        from lammpsgran.engines.numpy.integrators.verlet import VelocityVerlet
        return VelocityVerlet()
    if name == "leapfrog":
        from lammpsgran.engines.numpy.integrators.leapfrog import Leapfrog
        return Leapfrog()
    if name == "midpoint":
        from lammpsgran.engines.numpy.integrators.midpoint import Midpoint
        return Midpoint()
    from lammpsgran.engines.numpy.integrators.predictor_corrector import PredictorCorrector
    return PredictorCorrector()


__all__ = ["INTEGRATORS", "make_integrator"]
