"""``leapfrog``: the seed report's staggered leapfrog (eq. 4-7), velocities at half steps.

    v(t + h/2) = v(t - h/2) + a(t) h          (4), spins (6) alike
    x(t + h)   = x(t) + v(t + h/2) h          (5)

The force at ``x(t)`` can only use the latest velocity, ``v(t - h/2)`` (the dashpot lags by
half a step, as in velocity Verlet).  One kick per step instead of two half kicks: the same
trajectory as velocity Verlet up to rounding -- the two half kicks of velocity Verlet add up
to this one kick -- but the velocities the dumps and ``thermo.csv`` show are ``v(t + h/2)``,
half a step ahead of the positions (so the kinetic energy during a contact differs from the
full-step one by ``O(h)``).  The first step starts the stagger with a half kick,
``v(h/2) = v(0) + a(0) h/2``.

Stability: for ``x'' = -w^2 x - g x'``, ``u' = (1 - g h) u - w^2 h x``, ``x' = x + h u'`` --
*the same map* as velocity Verlet's (:func:`lammpsgran.integrators.verlet.verlet_bound`), so
``h < (sqrt(g^2 + 4 w^2) - g) / w^2``, ``2/w`` undamped; the schemes differ only in the
velocity they report.
"""

from __future__ import annotations

import numpy as np

from lammpsgran.integrators.base import Integrator
from lammpsgran.integrators.verlet import verlet_amplification, verlet_bound


class Leapfrog(Integrator):
    name = "leapfrog"
    velocities = "half step ahead (v(t + dt/2))"
    formula = "(sqrt(gamma^2 + 4 w^2) - gamma)/w^2 (the map of velocity Verlet)"

    @classmethod
    def bound(cls, w: float, gamma: float = 0.0) -> float:
        return verlet_bound(w, gamma)

    @classmethod
    def amplification(cls, w: float, gamma: float, h: float) -> float:
        return verlet_amplification(w, gamma, h)

    @classmethod
    def step_1d(cls, mem, accel, gap, x, u, dt, n):
        # u holds v_{n-1/2}: one full kick with the force at x_n (the first a half kick,
        # which starts the stagger), then the drift
        u = u + (dt if n > 1 else 0.5 * dt) * mem["a"]
        x = x + dt * u
        mem["a"] = accel(x, u)
        return x, u

    def setup(self, state, model) -> None:
        self.ops.setup(state, model)
        self.started = False

    def saved(self) -> dict:
        return {"started": np.array(self.started)}

    def restore(self, state, data: dict) -> None:
        self.started = bool(data["started"])

    def step(self, state, model, *, energy: bool = False):
        ops = self.ops
        v, f, x, omega, torque, dtfm, dtirot, t2, t1 = ops.free_slices(state, model)
        kick = 1.0 if self.started else 0.5     # the first kick starts the stagger
        self.started = True
        np.multiply(dtfm, f, out=t2)             # dtfm = h/2 / m
        t2 *= 2.0 * kick
        v += t2                                  # v(t + h/2) = v(t - h/2) + h f/m
        np.add(x, np.multiply(model.dt, v, out=t2), out=x)
        if model.touching:
            np.multiply(dtirot, torque, out=t1)
            t1 *= 2.0 * kick
            omega += t1
        state.step += 1
        ops.place_wheel(state, model, state.step)
        if ops.needs_rebuild(state, model):
            ops.build_neighbors(state, model)
        ops.compute_forces(state, model, energy=energy)
        return state
