"""``velocity-verlet``: LAMMPS's ``fix nve/sphere disc`` (``fix nve`` for Lennard-Jones), the
default and the only scheme LAMMPS runs.

``v += h/2 f/m``, ``x += h v``, forces at ``x(t+h)`` with the half-step velocity (the dashpot
sees ``v(t+h/2)``, so damping is first order in ``gamma h``), ``v += h/2 f/m``; spins alike.
The steps are :func:`lammpsgran.engines.numpy.integrate.step` itself, so the trajectories are
bit for bit those the equivalence tests compare with LAMMPS.

Stability (:func:`lammpsgran.timestep.verlet_bound`): for ``x'' = -w^2 x - g x'`` the step is
the linear map ``u' = (1 - g h) u - w^2 h x``, ``x' = (1 - w^2 h^2) x + h (1 - g h) u`` with
``u = v_{n-1/2}``; trace ``2 - w^2 h^2 - g h``, determinant ``1 - g h``; Jury's conditions
give ``w^2 h^2 + 2 g h < 4``, i.e. ``h < (sqrt(g^2 + 4 w^2) - g) / w^2`` (``2/w`` undamped).
"""

from __future__ import annotations

from lammpsgran.engines.numpy import integrate
from lammpsgran.timestep import verlet_bound


class VelocityVerlet:
    name = "velocity-verlet"
    #: the velocities a dump shows are at the same instant as the positions
    velocities = "full step"
    bound = staticmethod(verlet_bound)

    def setup(self, state, model) -> None:
        integrate.setup(state, model)

    def step(self, state, model, *, energy: bool = False):
        return integrate.step(state, model, energy=energy)

    def saved(self) -> dict:
        return {}           # the engine's state is all there is

    def restore(self, state, data: dict) -> None:
        pass
