"""``velocity-verlet``: LAMMPS's ``fix nve/sphere disc`` (``fix nve`` for Lennard-Jones), the
default and the only scheme LAMMPS runs.

``v += h/2 f/m``, ``x += h v``, forces at ``x(t+h)`` with the half-step velocity (the dashpot
sees ``v(t+h/2)``, so damping is first order in ``gamma h``), ``v += h/2 f/m``; spins alike.
The engine's steps are :func:`lammpsgran.engines.numpy.integrate.step` itself, so the
trajectories are bit for bit those the equivalence tests compare with LAMMPS.

Stability (:func:`verlet_bound`): for ``x'' = -w^2 x - g x'`` the step is the linear map
``u' = (1 - g h) u - w^2 h x``, ``x' = (1 - w^2 h^2) x + h (1 - g h) u`` with
``u = v_{n-1/2}``; trace ``2 - w^2 h^2 - g h``, determinant ``1 - g h``; Jury's conditions
give ``w^2 h^2 + 2 g h < 4``, i.e. ``h < (sqrt(g^2 + 4 w^2) - g) / w^2`` (``2/w`` undamped).
"""

from __future__ import annotations

import math

from lammpsgran.integrators.base import Integrator, two_by_two_radius


def verlet_bound(w: float, gamma: float = 0.0) -> float:
    """Largest stable step [s] of velocity Verlet with half-step-velocity damping for
    ``x'' = -w^2 x - gamma x'``.  With ``u_n = v_{n-1/2}`` the step is the linear map
    ``u' = (1 - g h) u - w^2 h x``, ``x' = (1 - w^2 h^2) x + h (1 - g h) u`` (trace
    ``2 - w^2 h^2 - g h``, determinant ``1 - g h``); Jury's criterion gives stability iff
    ``w^2 h^2 + 2 g h < 4``: ``h < (sqrt(g^2 + 4 w^2) - g) / w^2`` (``2/w`` undamped,
    ``-> 2/g`` overdamped).  ``w`` [rad/s], ``gamma`` [1/s]."""
    if w <= 0:
        return 2.0 / gamma if gamma > 0 else math.inf
    return (math.sqrt(gamma * gamma + 4.0 * w * w) - gamma) / (w * w)


def verlet_amplification(w: float, gamma: float, h: float) -> float:
    """Spectral radius of velocity Verlet's map (trace ``2 - w^2 h^2 - g h``, determinant
    ``1 - g h``)."""
    return two_by_two_radius(2.0 - w * w * h * h - gamma * h, 1.0 - gamma * h)


class VelocityVerlet(Integrator):
    name = "velocity-verlet"
    velocities = "full step"
    formula = "(sqrt(gamma^2 + 4 w^2) - gamma)/w^2"

    @classmethod
    def bound(cls, w: float, gamma: float = 0.0) -> float:
        return verlet_bound(w, gamma)

    @classmethod
    def amplification(cls, w: float, gamma: float, h: float) -> float:
        return verlet_amplification(w, gamma, h)

    @classmethod
    def step_1d(cls, mem, accel, gap, x, u, dt, n):
        uh = u + 0.5 * dt * mem["a"]
        x = x + dt * uh
        a = mem["a"] = accel(x, uh)
        return x, uh + 0.5 * dt * a

    def step(self, state, model, *, energy: bool = False):
        return self.ops.step(state, model, energy=energy)
