"""``predictor-corrector``: velocity Verlet whose force is evaluated with a predicted
full-step velocity, plus an impulse correction on the steps a contact starts or ends in --
second order for velocity-dependent (damped) contact forces, at one force evaluation a step.

Velocity Verlet (LAMMPS) evaluates the dashpot with the half-step velocity ``v_{n+1/2}``, an
``O(h)`` lag: its restitution error is first order in ``gamma h``.  Here:

1. ``v_{n+1/2} = v_n + h/2 a_n``, ``x_{n+1} = x_n + h v_{n+1/2}`` (spins alike);
2. predictor: ``v_p = v_n + h a_n`` (``O(h^2)``), the velocity every force (dashpot,
   tangential slip, Coulomb) sees at ``x_{n+1}``;
3. onset/exit correction (:func:`onset_exit_correction`): a contact that
   started inside the step -- its gap ``q = (r_i + r_j)^2 - r^2`` changed sign -- had its force
   for a fraction of the step only: the velocity-dependent part of its first force (all but
   the normal spring, :meth:`~lammpsgran.laws.base.ContactLaw.elastic_ccel`) is weighted by
   ``s + 1/2`` with ``s = q_{n+1} / (q_{n+1} - q_n)``; a contact that ended inside the step
   gets back (or returns) the part of its last dissipative force beyond the instant it
   ended, ``f_n (s' - 1/2)``, ``s' = q_n / (q_n - q_{n+1})``.  A dashpot's force jumps at
   contact, so without this the *onset phase* alone makes any fixed-step scheme first order;
   the spring's force is continuous there and is left alone, so an undamped contact (and
   Lennard-Jones, which has no velocity-dependent force) is integrated exactly as velocity
   Verlet does;
4. corrector: ``v_{n+1} = v_{n+1/2} + h/2 a_{n+1}``.

Local errors: the predicted velocity is off by ``O(h^2)``, so the force by ``O(gamma h^2)``
and the velocity by ``O(h^3)`` per step; the onset/exit impulses by ``O(h^2)`` once per
contact.  Globally ``O(h^2)`` for the restitution and the contact time, measured in
``tests/engines/numpy/test_integrators.py`` and ``reference/figures/integrator-order.png``.  Rotation and
the Cundall-Strack history are advanced as in velocity Verlet.

Stability (:func:`predictor_corrector_bound`): undamped, velocity
Verlet's ``2/w``; damped, the state ``(x, v, a)`` evolves by
``x' = x + h v + h^2/2 a``, ``a' = -w^2 x' - g (v + h a)``, ``v' = v + h/2 (a + a')``, stable
below the bisected root of its spectral radius (``-> 1/g`` when the dashpot dominates,
against velocity Verlet's ``2/g``).
"""

from __future__ import annotations

import numpy as np

from lammpsgran.integrators.base import Integrator, spectral_radius
from lammpsgran.integrators.verlet import verlet_bound


def _pc_matrix(w: float, gamma: float, h: float) -> np.ndarray:
    c = w * w
    a = np.array([-c, -(c * h + gamma), -(c * h * h / 2 + gamma * h)])
    x = np.array([1.0, h, h * h / 2])
    v = np.array([0.0, 1.0, h / 2]) + (h / 2) * a
    return np.vstack([x, v, a])


def predictor_corrector_bound(w: float, gamma: float = 0.0) -> float:
    """Velocity Verlet whose force is evaluated with a *predicted full-step velocity*
    ``v_p = v_n + h a_n`` instead of the half-step one (the dashpot is then second order).
    The state is ``(x_n, v_n, a_n)``, ``a_n`` being the force of the last evaluation:

        x' = x + h v + h^2/2 a
        a' = -w^2 x' - g (v + h a) = -w^2 x - (w^2 h + g) v - (w^2 h^2/2 + g h) a
        v' = v + h/2 a + h/2 a'

    Undamped, ``a'`` depends on ``x'`` only and the map is velocity Verlet's: ``h < 2/w``.
    Damped, the 3x3 map's characteristic cubic has no convenient closed root; the bound is
    where its spectral radius first exceeds 1, found by bisection (``-> 1/g`` when the
    dashpot dominates, against velocity Verlet's ``2/g``: the extrapolated velocity
    overshoots).  E.g. ``w = 6430``, ``g = 1e4``: 91.5 us (velocity Verlet 152 us).
    The onset/exit impulse correction (:class:`PredictorCorrector`) acts only on the steps a contact starts or ends in and does not
    enter the lasting contact's map.  ``w`` [rad/s], ``gamma`` [1/s]; returns [s]."""
    if gamma <= 0:
        return verlet_bound(w, 0.0)
    if w <= 0:
        w = 1e-12 * gamma
    def unstable(h):
        return spectral_radius(_pc_matrix(w, gamma, h)) > 1.0 + 1e-12
    hi = verlet_bound(w, gamma)
    while not unstable(hi):
        hi *= 1.5
    lo = hi / 2
    while unstable(lo):
        hi, lo = lo, lo / 2
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if unstable(mid):
            hi = mid
        else:
            lo = mid
    return lo


def onset_exit_correction(raw, dis, dis_prev, q, q_prev):
    """The predictor-corrector's impulse correction for a force that switches on or off
    inside a step: a dashpot's jump at first contact (or at the end, for ``gran/hooke``).

    A force evaluated at step ``n`` is applied by the half kicks over ``[t_{n-1/2},
    t_{n+1/2}]``.  A contact that starts at ``t* = t_n - s h`` (``s = q_n / (q_n - q_{n-1})``
    from the linear gap ``q``, exact in free flight) should act from ``t*``: the
    velocity-dependent part ``dis`` of its first force is weighted by ``s + 1/2``.  A contact
    that ended at ``t* = t_{n-1} + s' h`` (``s' = q_{n-1} / (q_{n-1} - q_n)``) had its last
    dissipative force ``dis_prev`` applied up to ``t_{n-1/2}`` instead of ``t*``: the
    difference ``dis_prev (s' - 1/2)`` is added now.  Both errors become ``O(h^2)``.  The
    elastic part (continuous at contact, ``kn delta -> 0``) is left alone, so an undamped
    contact is integrated exactly as velocity Verlet does.  Arrays of one shape (or
    broadcasting): ``raw`` the force (or acceleration) as evaluated, ``dis`` / ``dis_prev``
    its velocity-dependent part now / at the last evaluation, ``q`` / ``q_prev`` the gaps
    (``> 0`` inside)."""
    onset = (q > 0) & (q_prev <= 0)
    gone = (q <= 0) & (q_prev > 0)
    if not (np.any(onset) or np.any(gone)):
        return raw
    with np.errstate(divide="ignore", invalid="ignore"):
        s_on = np.where(onset, q / (q - q_prev), 0.0)
        s_off = np.where(gone, q_prev / (q_prev - q), 0.0)
    return np.where(onset, raw + dis * (s_on - 0.5),
                    np.where(gone, raw + dis_prev * (s_off - 0.5), raw))


# cc, i, j, dx, dy, rsq, fx, fy, tor, energy of the engine's PairTerms
_FIELDS = (0, 1, 2, 3, 4, 5, 9, 10, 11, 12, 14)


class PredictorCorrector(Integrator):
    name = "predictor-corrector"
    velocities = "full step"
    formula = "2/w undamped; damped: spectral radius of the (x, v, a) map = 1"

    # ---------------------------------------------------------------- stability
    @classmethod
    def bound(cls, w: float, gamma: float = 0.0) -> float:
        return predictor_corrector_bound(w, gamma)

    @classmethod
    def amplification(cls, w: float, gamma: float, h: float) -> float:
        return spectral_radius(_pc_matrix(w, gamma, h))

    # ----------------------------------------------------- one-dimensional collisions
    @classmethod
    def start_1d(cls, accel, gap, x, u) -> dict:
        a = accel(x, u)
        return {"a": a, "q": gap(x), "d": a - accel(x, np.zeros_like(u))}

    @classmethod
    def step_1d(cls, mem, accel, gap, x, u, dt, n):
        uh = u + 0.5 * dt * mem["a"]
        x = x + dt * uh
        raw = accel(x, u + dt * mem["a"])
        dis = raw - accel(x, np.zeros_like(u))      # the velocity-dependent part
        q = gap(x)
        a = mem["a"] = onset_exit_correction(raw, dis, mem["d"], q, mem["q"])
        mem["q"], mem["d"] = q, dis
        return x, uh + 0.5 * dt * a

    # --------------------------------------------------------------- per-pair memory
    def _gaps(self, state) -> np.ndarray:
        """``q = cut^2 - r^2`` (P,) of every neighbour-list pair (> 0: interacting)."""
        i, j = state.ij
        d = state.x.take(i, axis=1, mode="clip")
        d -= state.x.take(j, axis=1, mode="clip")
        d *= d
        return state.pair_cut2 - (d[0] + d[1])

    def _carry(self, state) -> None:
        """Keep ``q_prev`` and ``f_prev`` of the pairs that survive a neighbour rebuild."""
        nl = state.nlist
        if nl is self.nlist:
            return
        q = np.full(len(nl), -1.0)     # a pair new to the list was beyond the skin: apart
        f = np.zeros((3, len(nl)))
        if self.nlist is not None and len(self.nlist) and len(nl):
            old = self.nlist.key
            pos = np.minimum(np.searchsorted(old, nl.key), len(old) - 1)
            hit = old[pos] == nl.key
            q[hit] = self.q_prev[pos[hit]]
            f[:, hit] = self.f_prev[:, pos[hit]]
        self.nlist, self.q_prev, self.f_prev = nl, q, f

    # ------------------------------------------------------------------ forces
    def forces(self, state, model, *, setup: bool = False, energy: bool = False) -> None:
        """The engine's force evaluation with the onset/exit correction, then gravity and
        the freeze of wall disks (the engine's ``accumulate``, as ``compute_forces``)."""
        self._carry(state)
        q = self._gaps(state)
        cc, i, j, dx, dy, rsq, fx, fy, tor, e, offset = self.ops._evaluate(
            state, model, None, not setup, energy, _FIELDS)
        raw = np.vstack([fx, fy, tor if tor is not None else np.zeros(len(fx))])
        rows, terms_i, terms_j = raw, i, j
        f_now = np.zeros((3, len(q)))
        if model.touching:
            # the velocity-dependent part: all but the normal spring (laws.elastic_ccel)
            r = np.sqrt(rsq)
            ri, rj = model.radius[i], model.radius[j]
            r_eff = ri * rj / (ri + rj)
            el = model.law.elastic_ccel(state.pair_radsum[cc] - r, 1.0 / r, r_eff)
            if model.wall_law is not None:       # the walls' own law on their pairs
                walls = cc >= state.nlist.first
                el[walls] = model.wall_law.elastic_ccel(
                    state.pair_radsum[cc[walls]] - r[walls], 1.0 / r[walls], r_eff[walls])
            dis = raw.copy()
            dis[0] -= dx * el
            dis[1] -= dy * el
            f_now[:, cc] = dis
            if not setup:
                onset = np.flatnonzero(self.q_prev[cc] <= 0)
                gone = np.flatnonzero((q <= 0) & (self.q_prev > 0))
                if len(onset):
                    k = cc[onset]
                    rows = raw.copy()
                    rows[:, onset] = onset_exit_correction(raw[:, onset], dis[:, onset], 0.0,
                                                           q[k], self.q_prev[k])
                if len(gone):
                    corr = onset_exit_correction(np.zeros((3, len(gone))), 0.0,
                                                 self.f_prev[:, gone], q[gone],
                                                 self.q_prev[gone])
                    terms_i = np.concatenate([i, state.ij[0, gone]])
                    terms_j = np.concatenate([j, state.ij[1, gone]])
                    rows = np.concatenate([rows, corr], axis=1)
                    if offset is not None:      # a pair that parted has no overlap left
                        offset = np.concatenate([offset, np.zeros(len(gone))])
        self.q_prev, self.f_prev = q, f_now
        fx, fy, tor = rows
        self.ops.accumulate(state, model, terms_i, terms_j, fx, fy, tor, e if energy else None,
                            offset)

    # ------------------------------------------------------------- checkpoints
    def saved(self) -> dict:
        """Each listed pair's gap and velocity-dependent force of the last evaluation (the
        list is the engine's, which a resume rebuilds identically)."""
        return {"q_prev": self.q_prev, "f_prev": self.f_prev}

    def restore(self, state, data: dict) -> None:
        self.nlist, self.q_prev, self.f_prev = state.nlist, data["q_prev"].copy(), \
            data["f_prev"].copy()

    # -------------------------------------------------------------------- steps
    def setup(self, state, model) -> None:
        self.ops.build_neighbors(state, model)
        self.nlist, self.q_prev, self.f_prev = state.nlist, np.zeros(len(state.nlist)), \
            np.zeros((3, len(state.nlist)))
        self.forces(state, model, setup=True, energy=True)

    def step(self, state, model, *, energy: bool = False):
        v, f, x, omega, torque, dtfm, dtirot, t2, t1 = self.ops.free_slices(state, model)
        vh = v + dtfm * f                        # v_{n+1/2}
        x += model.dt * vh
        v += 2.0 * dtfm * f                      # the predictor v_p = v_n + h a_n
        wh = None
        if model.touching:
            wh = omega + dtirot * torque
            omega += 2.0 * dtirot * torque
        state.step += 1
        self.ops.place_wheel(state, model, state.step)
        if self.ops.needs_rebuild(state, model):
            self.ops.build_neighbors(state, model)
        self.forces(state, model, energy=energy)
        np.add(vh, np.multiply(dtfm, f, out=t2), out=v)      # corrector
        if model.touching:
            np.add(wh, np.multiply(dtirot, torque, out=t1), out=omega)
        return state
