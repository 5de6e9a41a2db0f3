"""``cundall-strack`` -- LAMMPS ``pair gran/hooke/history`` (Cundall & Strack, Geotechnique 29,
47 (1979)).

Same normal force as :mod:`.hooke`; the tangential force is a spring on the accumulated
tangential displacement plus a dashpot, ``F_t = -(kt xi + m_eff gamma_t v_t)``, rescaled to
``mu |F_n|`` when it exceeds it (the spring history is rescaled with it).  With ``mu = 0`` the
Coulomb cap is zero, so no tangential force exists and no history is kept (the engines run
plain Hooke physics).
"""

from __future__ import annotations

import numpy as np

from lammpsgran.laws import params as P
from lammpsgran.laws.base import SpringDashpot, as_pair, register
from lammpsgran.laws.collision import hooke_collision, hooke_gamma_for_restitution
from lammpsgran.laws.contact import normal_force


@register
class CundallStrack(SpringDashpot):
    name = "cundall-strack"
    about = ("linear spring-dashpot, tangential spring on the slip history plus a dashpot, "
             "capped by Coulomb (LAMMPS gran/hooke/history; Cundall & Strack 1979)")
    parameters = (P.KN, P.KT, P.GAMMA_N, P.GAMMA_T, P.MU, P.MATERIAL)
    example = {"kn": 3200.0, "gamma_n": 2000.0, "gamma_t": 1000.0, "mu": 0.28}

    @property
    def history(self) -> bool:
        """A slip history only where a tangential force can exist (``mu > 0``)."""
        return self.mu != 0

    def collision(self, pair) -> tuple[float, float]:
        return hooke_collision(self.kn, self.gamma_n, as_pair(pair).m_eff)

    def damping_for_restitution(self, e: float, pair) -> float:
        return hooke_gamma_for_restitution(self.kn, as_pair(pair).m_eff, e)

    def pair_force(self, k, history=None, dt: float = 0.0, update: bool = False):
        """LAMMPS ``gran/hooke/history``.  ``history = (shear1, shear2)`` (M,) [m] is the
        accumulated tangential displacement of each contact (zero for a new contact).  In
        LAMMPS's order:

        1. if ``update``: ``shear += vtr dt`` (the increment uses the relative surface velocity);
        2. ``shrmag = |shear|`` (taken *before* the projection);
        3. if ``update``: project ``shear`` onto the current tangent plane (remove its component
           along ``del``) -- the history follows the rotating contact;
        4. ``F_t = -(kt shear + m_eff gamma_t vtr)``;
        5. Coulomb: if ``|F_t| > mu |F_n|`` then, when ``shrmag != 0``, rescale ``F_t`` to
           ``mu |F_n|`` and set the history to the spring length consistent with it,
           ``shear = (fn/fs)(shear + m_eff gamma_t vtr / kt) - m_eff gamma_t vtr / kt``;
           when ``shrmag == 0`` the tangential force is zero.

        ``update`` is ``"setup"`` on the setup force evaluation of a run (LAMMPS's
        ``update->setupflag``; step 0): the history is not advanced (steps 1 and 3 skipped)
        but the Coulomb rescale of step 5 is kept, as ``compute()`` does it outside ``if
        (shearupdate)`` -- it matters when a run follows another (``run.settle``), whose
        histories are not zero.  ``update`` is False for the dump-time ``single()``, which
        keeps nothing (use the returned history only when ``update``).
        """
        kt, gamma_t, mu = self.kt, self.gamma_t, self.mu
        ccel = normal_force(k, self.kn, self.gamma_n, k.vnnr)
        if history is None:               # mu = 0: the Coulomb cap is zero
            zero = np.zeros_like(ccel)
            return ccel, zero, zero.copy(), None
        # Both components as one (2, M) array, updated in place: the same arithmetic, in the
        # same order, as the per-component expressions in the comments (half the NumPy
        # calls, and an update in place streams one array less through the cache).
        d = k.d if k.d is not None else np.vstack([k.dx, k.dy])
        vtr = k.vtr if k.vtr is not None else np.vstack([k.vtr1, k.vtr2])
        s = np.array(history, dtype=float)           # (2, M), a copy: (s1, s2)
        if update is True:
            s += np.multiply(vtr, dt)                 # s1 += vtr1 dt
        q = np.multiply(s, s)
        shrmag = q[0]
        shrmag += q[1]
        np.sqrt(shrmag, out=shrmag)                   # shrmag = sqrt(s1 s1 + s2 s2)
        if update is True:
            p = np.multiply(s, d)
            rsht = p[0]
            rsht += p[1]
            rsht *= k.rsqinv                          # rsht = (s1 dx + s2 dy) / r^2
            s -= np.multiply(d, rsht)                 # s1 -= rsht dx
        damp = np.multiply(vtr, k.meff * gamma_t)     # damp1 = m_eff gamma_t vtr1
        fs = np.multiply(s, kt)
        fs += damp
        np.negative(fs, out=fs)                       # fs1 = -(kt s1 + damp1)
        fsq = np.multiply(fs, fs)
        fsm = fsq[0]
        fsm += fsq[1]
        np.sqrt(fsm, out=fsm)                         # |F_t|
        fn = np.multiply(ccel, k.r)
        np.abs(fn, out=fn)
        fn *= mu                                      # fn = mu |ccel r|
        over = fsm > fn
        if over.any():
            s1, s2, fs1, fs2 = s[0], s[1], fs[0], fs[1]
            idx = np.flatnonzero(over)
            slip = idx[shrmag[idx] != 0.0]
            stuck = idx[shrmag[idx] == 0.0]
            scale = fn[slip] / fsm[slip]
            if update and kt != 0.0:
                d1 = damp[0, slip] / kt
                d2 = damp[1, slip] / kt
                s1[slip] = scale * (s1[slip] + d1) - d1
                s2[slip] = scale * (s2[slip] + d2) - d2
            fs1[slip] *= scale
            fs2[slip] *= scale
            fs1[stuck] = 0.0
            fs2[stuck] = 0.0
        return ccel, fs[0], fs[1], s

    def with_walls(self) -> "CundallStrack":
        """The form that runs when the walls have their own contact (``[walls.contact]``):
        :class:`CundallStrackGranular`, the same law in LAMMPS ``pair granular``'s
        formulation, whose per-type-pair coefficients give the walls theirs."""
        return CundallStrackGranular(**{k: getattr(self, k) for k in self.recorded()})


class CundallStrackGranular(CundallStrack):
    """Cundall-Strack as LAMMPS's ``pair granular`` computes it (``hooke kn gamma_n damping
    mass_velocity tangential linear_history kt x_gamma_t mu``, ``x_gamma_t = gamma_t /
    gamma_n``), the form that runs when the walls have their own contact: the same spring,
    dashpot and Coulomb cap, but

    * the slip history is turned into the tangent plane keeping its length, where it has
      left it, and then advanced (gran/hooke/history advances it, then projects it);
    * torques act about the middle of the overlap (lever ``r - delta/2``);
    * the tangential dashpot is ``x_gamma_t (gamma_n m_eff)`` (``0`` when ``gamma_n = 0``:
      pair granular builds it from the normal one).

    Over a 200-step oblique collision it parts from gran/hooke/history by 3.6e-8 m.  Not a
    ``contact.model`` of its own: the record is cundall-strack's."""

    contact_lever = True
    dump_writes_history = True

    def contact_kinematics(self, d, rsq, radsum, vr, wsum, meff, r_eff):
        from lammpsgran.laws.contact import granular_kinematics
        return granular_kinematics(d, rsq, radsum, vr, wsum, meff, r_eff)

    def with_walls(self) -> "CundallStrackGranular":
        return self

    def pair_force(self, k, history=None, dt: float = 0.0, update: bool = False):
        """``pair granular`` ``hooke`` + ``mass_velocity`` + ``linear_history`` in its order:
        ``F_n = kn delta - (gamma_n m_eff) v_nn``, ``F_scrit = |F_n| mu``, then the history
        spring ``k_s = kt`` with the dashpot ``x_gamma_t gamma_n m_eff``
        (:func:`~lammpsgran.laws.contact.history_spring`)."""
        from lammpsgran.laws.contact import history_spring
        dp = self.gamma_n * k.meff
        fn = self.kn * k.overlap - dp * k.vnn
        ccel = fn * k.rinv
        if history is None:
            zero = np.zeros_like(ccel)
            return ccel, zero, zero.copy(), None
        x = self.gamma_t / self.gamma_n if self.gamma_n else 0.0
        fs1, fs2, h = history_spring(k, history, self.kt, x * dp, np.abs(fn) * self.mu, dt,
                                     update)
        return ccel, fs1, fs2, h

    def pair_torque(self, k, fs1, fs2):
        from lammpsgran.laws.contact import contact_point_torque
        return contact_point_torque(k, fs1, fs2)
