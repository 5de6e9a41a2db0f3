"""``midpoint``: the two-step midpoint rule -- the three-level leapfrog of the seed's
stability analysis (eq. 24-26) -- applied to the first-order system ``U = (x, v, omega)``:

    U_{n+1} = U_{n-1} + 2 h F(U_n),     F = (v, f(x, v)/m, torque/I)

Forces use the *full-step* velocity ``v_n`` (the dashpot is time-centred).  The first step
is one velocity Verlet step followed by a force evaluation at ``(x_1, v_1)``.

Stability (:func:`midpoint_bound`): for ``x'' = -w^2 x - g x'`` each eigenvalue ``lambda``
of the Jacobian gives ``z^2 - 2 h lambda z - 1 = 0`` (eq. 26); the roots multiply to ``-1``,
so both are on the unit circle only if ``h lambda`` is imaginary with ``|h lambda| < 1``.
Undamped (``lambda = +- i w``): ``h < 1/w``, the seed's bound and half velocity Verlet's.
**Damped, no dt is stable**: the parasitic root ``z_2 ~ -exp(-h lambda)`` has
``|z_2| = exp(g h/2) > 1`` -- a period-2 (step-to-step alternating) mode that grows like
``exp(g t/2)`` in *time*, whatever dt.  Where it shows:

* in free flight (``lambda = 0``) the parasitic root is ``-1``: the even and odd steps carry
  two independent copies of the velocity, so after a collision the outgoing velocity
  alternates between two values (:func:`lammpsgran.timestep.collide` reports both, ``e`` and
  ``e_alt``), even for an undamped contact;
* in a lasting damped contact (``rest``) the alternating mode grows by ``e`` every ``2/g``
  seconds until the disk is thrown off: ``lammpsgran stability rest --engine numpy --set
  run.integrator=midpoint`` finds every case unstable.
"""

from __future__ import annotations

import math

import numpy as np

from lammpsgran.integrators.base import Integrator, spectral_radius


def midpoint_bound(w: float, gamma: float = 0.0) -> float:
    """The two-step midpoint rule (three-level leapfrog) that the seed's stability analysis
    (eq. 24-26) studies: ``U_{n+1} = U_{n-1} + 2 h F(U_n)`` for the first-order system
    ``U = (x, v)``, ``F = (v, -w^2 x - g v)``.  Each eigenvalue ``lambda`` of ``F``'s
    Jacobian (``lambda = -g/2 +- i sqrt(w^2 - g^2/4)``) gives the characteristic equation
    ``z^2 - 2 h lambda z - 1 = 0`` (eq. 26), whose roots multiply to ``-1``: both lie on the
    unit circle only when ``h lambda`` is imaginary with ``|h lambda| < 1``.

    * undamped (``g = 0``, ``lambda = +- i w``): stable iff ``h < 1/w`` -- the seed's bound,
      half of velocity Verlet's ``2/w``;
    * damped (``g > 0``): ``Re lambda < 0`` and the *parasitic* root
      ``z_2 = h lambda - sqrt(1 + h^2 lambda^2) ~ -exp(-h lambda)`` has
      ``|z_2| ~ exp(g h / 2) > 1``: an alternating (period-2) mode grows like
      ``exp(g t / 2)`` whatever ``h`` is.  No dt is stable: returns 0.

    ``w`` [rad/s], ``gamma`` [1/s]; returns [s]."""
    if gamma > 0:
        return 0.0
    return 1.0 / w if w > 0 else math.inf


class Midpoint(Integrator):
    name = "midpoint"
    velocities = "full step"
    formula = "1/w undamped; no stable dt with damping (parasitic root exp(gamma dt/2))"
    alternates = True

    @classmethod
    def bound(cls, w: float, gamma: float = 0.0) -> float:
        return midpoint_bound(w, gamma)

    @classmethod
    def amplification(cls, w: float, gamma: float, h: float) -> float:
        """The two-level map on ``(x_{n-1}, v_{n-1}, x_n, v_n)``."""
        j = np.array([[0.0, 1.0], [-w * w, -gamma]])
        m = np.block([[np.zeros((2, 2)), np.eye(2)], [np.eye(2), 2 * h * j]])
        return spectral_radius(m)

    @classmethod
    def law_bound(cls, law, pair) -> tuple[float, float, float]:
        """Any damping of a granular law -- ciamarra's too, which damps the loading only --
        gives the parasitic root
        ``|z| > 1``: no stable step; the reference is the undamped ``1/w``."""
        w, g = law.stability_mode(pair)
        if g > 0:
            return 0.0, g, midpoint_bound(w)
        return midpoint_bound(w, g), g, 0.0

    @classmethod
    def run_1d(cls, accel, gap, x, u, dt, n_max, stop):
        """Both levels are returned: ``(x_n, u_n, x_{n-1}, u_{n-1}, n)`` (the two parity
        classes of the velocity)."""
        a = accel(x, u)
        # the engine's starter: one velocity Verlet step, then the force at (x_1, v_1)
        uh = u + 0.5 * dt * a
        xp, up = x, u
        x = x + dt * uh
        u = uh + 0.5 * dt * accel(x, uh)
        n = 1
        while n < n_max:
            a = accel(x, u)
            xn, un = xp + 2.0 * dt * u, up + 2.0 * dt * a
            xp, up, x, u = x, u, xn, un
            n += 1
            if stop(x, u, xp, up):
                break
        return x, u, xp, up, n

    def setup(self, state, model) -> None:
        self.ops.setup(state, model)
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
        ops = self.ops
        v, f, x, omega, torque, dtfm, dtirot, t2, t1 = ops.free_slices(state, model)
        if self.prev is None:
            # starter: one velocity Verlet step, then the force at the full-step velocity
            # (history not advanced twice: that evaluation is setup-like)
            saved = (x.copy(), v.copy(), omega.copy())
            ops.step(state, model, energy=energy)
            ops.compute_forces(state, model, setup=True, energy=energy)
            self.prev = saved
            return state
        xp, vp, wp = self.prev
        # U_{n+1} = U_{n-1} + 2 h F(U_n), written into the n-1 buffers, which then swap in
        xp += (2.0 * model.dt) * v
        np.multiply(dtfm, f, out=t2)             # dtfm = h/2 / m: 2 h f/m = 4 dtfm f
        t2 *= 4.0
        vp += t2
        if model.touching:
            np.multiply(dtirot, torque, out=t1)
            t1 *= 4.0
            wp += t1
        self.prev = (x.copy(), v.copy(), omega.copy())
        x[...] = xp
        v[...] = vp
        omega[...] = wp
        state.step += 1
        ops.place_wheel(state, model, state.step)
        if ops.needs_rebuild(state, model):
            ops.build_neighbors(state, model)
        ops.compute_forces(state, model, energy=energy)
        return state
