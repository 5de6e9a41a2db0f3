"""``midpoint``: the two-step midpoint rule -- the three-level leapfrog of the seed's
stability analysis (eq. 24-26) -- applied to the first-order system ``U = (x, v, omega)``:

    U_{n+1} = U_{n-1} + 2 h F(U_n),     F = (v, f(x, v)/m, torque/I)

Forces use the *full-step* velocity ``v_n`` (the dashpot is time-centred).  The first step
is one velocity Verlet step followed by a force evaluation at ``(x_1, v_1)``.

Stability (:func:`lammpsgran.timestep.midpoint_bound`): for ``x'' = -w^2 x - g x'`` each
eigenvalue ``lambda`` of the Jacobian gives ``z^2 - 2 h lambda z - 1 = 0`` (eq. 26); the
roots multiply to ``-1``, so both are on the unit circle only if ``h lambda`` is imaginary
with ``|h lambda| < 1``.  Undamped (``lambda = +- i w``): ``h < 1/w``, the seed's bound and
half velocity Verlet's.  **Damped, no dt is stable**: the parasitic root
``z_2 ~ -exp(-h lambda)`` has ``|z_2| = exp(g h/2) > 1`` -- a period-2 (step-to-step
alternating) mode that grows like ``exp(g t/2)`` in *time*, whatever dt.  Where it shows:

* in free flight (``lambda = 0``) the parasitic root is ``-1``: the even and odd steps carry
  two independent copies of the velocity, so after a collision the outgoing velocity
  alternates between two values (:func:`lammpsgran.timestep.collide` reports both, ``e`` and
  ``e_alt``), even for an undamped contact;
* in a lasting damped contact (``rest``) the alternating mode grows by ``e`` every ``2/g``
  seconds until the disk is thrown off: ``lammpsgran stability rest --engine numpy --set
  run.integrator=midpoint`` finds every case unstable.
"""

from __future__ import annotations

import numpy as np

from lammpsgran.engines.numpy import integrate
from lammpsgran.timestep import midpoint_bound


class Midpoint:
    name = "midpoint"
    velocities = "full step"
    bound = staticmethod(midpoint_bound)

    def setup(self, state, model) -> None:
        integrate.setup(state, model)
        self.prev = None

    def saved(self) -> dict:
        """The level n-1 (absent before the starter step)."""
        if self.prev is None:
            return {}
        return dict(zip(("prev_x", "prev_v", "prev_omega"), self.prev))

    def restore(self, state, data: dict) -> None:
        self.prev = (tuple(data[k].copy() for k in ("prev_x", "prev_v", "prev_omega"))
                     if "prev_x" in data else None)

    def step(self, state, model, *, energy: bool = False):
        v, f, x, omega, torque, dtfm, dtirot, t2, t1 = integrate._free(state, model)
        if self.prev is None:
            # starter: one velocity Verlet step, then the force at the full-step velocity
            # (history not advanced twice: that evaluation is setup-like)
            saved = (x.copy(), v.copy(), omega.copy())
            integrate.step(state, model, energy=energy)
            integrate.compute_forces(state, model, setup=True, energy=energy)
            self.prev = saved
            return state
        xp, vp, wp = self.prev
        # U_{n+1} = U_{n-1} + 2 h F(U_n), written into the n-1 buffers, which then swap in
        xp += (2.0 * model.dt) * v
        np.multiply(dtfm, f, out=t2)             # dtfm = h/2 / m: 2 h f/m = 4 dtfm f
        t2 *= 4.0
        vp += t2
        if model.granular:
            np.multiply(dtirot, torque, out=t1)
            t1 *= 4.0
            wp += t1
        self.prev = (x.copy(), v.copy(), omega.copy())
        x[...] = xp
        v[...] = vp
        omega[...] = wp
        state.step += 1
        integrate.place_wheel(state, model, state.step)
        if integrate.needs_rebuild(state, model):
            integrate.build_neighbors(state, model)
        integrate.compute_forces(state, model, energy=energy)
        return state
