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

Stability (:func:`lammpsgran.timestep.leapfrog_bound`): for ``x'' = -w^2 x - g x'``,
``u' = (1 - g h) u - w^2 h x``, ``x' = x + h u'`` -- velocity Verlet's map -- so
``h < (sqrt(g^2 + 4 w^2) - g) / w^2``, ``2/w`` undamped.
"""

from __future__ import annotations

import numpy as np

from lammpsgran.engines.numpy import integrate
from lammpsgran.timestep import leapfrog_bound


class Leapfrog:
    name = "leapfrog"
    velocities = "half step ahead (v(t + dt/2))"
    bound = staticmethod(leapfrog_bound)

    def setup(self, state, model) -> None:
        integrate.setup(state, model)
        self.started = False

    def saved(self) -> dict:
        return {"started": np.array(self.started)}

    def restore(self, state, data: dict) -> None:
        self.started = bool(data["started"])

    def step(self, state, model, *, energy: bool = False):
        v, f, x, omega, torque, dtfm, dtirot, t2, t1 = integrate._free(state, model)
        kick = 1.0 if self.started else 0.5     # the first kick starts the stagger
        self.started = True
        np.multiply(dtfm, f, out=t2)             # dtfm = h/2 / m
        t2 *= 2.0 * kick
        v += t2                                  # v(t + h/2) = v(t - h/2) + h f/m
        np.add(x, np.multiply(model.dt, v, out=t2), out=x)
        if model.granular:
            np.multiply(dtirot, torque, out=t1)
            t1 *= 2.0 * kick
            omega += t1
        state.step += 1
        integrate.place_wheel(state, model, state.step)
        if integrate.needs_rebuild(state, model):
            integrate.build_neighbors(state, model)
        integrate.compute_forces(state, model, energy=energy)
        return state
