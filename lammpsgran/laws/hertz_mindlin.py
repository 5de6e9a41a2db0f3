"""``hertz-mindlin`` -- Hertz's normal force, Mindlin's tangential stiffness with Coulomb
friction and a slip history, and a damping that gives the material's restitution, as LAMMPS's
``pair granular`` computes them (``hertz/material E e nu damping coeff_restitution
tangential mindlin NULL x_gamma_t mu``; the wheel's LAMMPS, 22 Jul 2025, read in its sources
and checked against it bit for bit: ``lammpsgran/engines/lammps/styles.py``).

The sphere law, applied to disks as LAMMPS does in 2D
-----------------------------------------------------
For two spheres of radii ``R_i, R_j`` with overlap ``delta`` (Hertz 1882; Johnson, *Contact
Mechanics* (1985) sec. 4.2): the contact radius ``a = sqrt(delta R_eff)``, ``R_eff = R_i R_j /
(R_i + R_j)``, and the normal force ``F_ne = (4/3) E* a delta = (4/3) E* sqrt(R_eff)
delta^(3/2)`` with ``1/E* = (1 - nu_i^2)/E_i + (1 - nu_j^2)/E_j``.  LAMMPS has no 2D contact
mechanics: in ``dimension 2`` the disks are spheres confined to a plane, and this is the law
they follow.  It is *not* the law of elastic disks pressed edge to edge: two cylinders touch
along a line, the force grows almost linearly with the approach (``delta ~ (P/pi E)(2
ln(4R/b) - 1)``, :mod:`lammpsgran.elastic.forcelaw`, logarithmic in the load), so the sphere
law is stiffer at large overlaps and softer at small ones than a real photoelastic disk; use
it where the literature does (comparisons with LIGGGHTS, Yade, MercuryDPM, EDEM) and the
spring-dashpot laws with ``[contact.material]`` (the line contact linearised at a typical
load) where the disks' own elasticity matters.

Normal damping: ``F_nd = -eta_n v_nn`` (``v_nn = (v_i - v_j) . n``, ``n`` from j to i) with
``eta_n = beta sqrt(m_eff F_ne / delta)`` and ``beta = -sqrt(5) ln(e) / sqrt(pi^2 + ln^2 e)``
(LAMMPS's ``coeff_restitution`` for a non-Hooke normal model; Tsuji, Tanaka & Ishida, Powder
Technol. 71, 239 (1992), have the same ``delta^(1/4)`` form).  The equation of a head-on
collision ``m_eff delta'' = -k sqrt(R_eff) delta^(3/2) - beta sqrt(m_eff k sqrt(R_eff))
delta^(1/4) delta'`` (``k = 4/3 E*``) is invariant under ``delta -> D delta``, ``t -> D^(-1/4)
t``: the restitution depends on ``beta`` alone, **not on the impact speed**, and the contact
time scales as ``v^(-1/5)`` (:meth:`HertzMindlin.collision`).  The restitution that
``beta`` gives is the ``e`` it is built from, to 1e-11 for e = 0.1 to 0.99 (the law's own
1-D model integrated to 1e-12, :func:`scaled_collision`; ``bench/bench_hertz.py``,
``tests/laws/test_hertz_mindlin.py``).  The normal force may turn slightly attractive at the
end of a contact (no ``limit_damping``), as LAMMPS computes it.

Tangential: Mindlin's stiffness ``k_s = 8 G* a``, ``1/G* = 2(2 - nu_i)(1 + nu_i)/E_i + 2(2 -
nu_j)(1 + nu_j)/E_j``, on the tangential displacement ``h`` kept per contact, plus a dashpot
``x_gamma_t eta_n`` on the relative surface velocity, capped by Coulomb at ``mu |F_n|`` (the
total normal force, damping included), in LAMMPS's order (see :meth:`HertzMindlin.pair_force`).
Torques act about the middle of the overlap: lever ``R_i - delta/2`` (the stock ``gran/*``
styles use the full radius).

Effective mass ``m_eff = m_i m_j / (m_i + m_j)``, a frozen wall disk infinitely massive (the
``fix freeze`` rule, as for the other laws).
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from lammpsgran.converters import in_range
from lammpsgran.laws import params as P
from lammpsgran.laws.base import ContactLaw, Pair, as_pair, register
from lammpsgran.laws.contact import (contact_point_torque, granular_kinematics,
                                      history_spring)

FOUR_THIRDS = 1.33333333333333333333      # LAMMPS's FOURTHIRDS (math_const.h)
#: the two constants of LAMMPS's coeff_restitution for a non-Hooke model, as its source
#: writes them: sqrt(3/2) and 2 sqrt(5/6), whose product is sqrt(5)
SQRT_3_2, TWO_SQRT_5_6 = 1.22474487139158894067, 1.82574185835055380345

TANGENTIAL_DAMPING = P.Param(
    "tangential_damping", in_range(0, 10), 1.0, "",
    "Mindlin's tangential dashpot as a multiple of the normal one (LAMMPS's x_gamma_t)")


def effective_modulus(e: float, nu: float) -> float:
    """``E* = 1 / ((1 - nu^2)/E + (1 - nu^2)/E)`` [Pa] of two disks of one material."""
    f = (1 - nu * nu) / e
    return 1 / (f + f)


def effective_shear_modulus(e: float, nu: float) -> float:
    """``G* = 1 / (2 (2 - nu)(1 + nu)/E + ...)`` [Pa] of two disks of one material."""
    g = 2 * (2 - nu) * (1 + nu) / e
    return 1 / (g + g)


def damping_coefficient(e: float) -> float:
    """``beta`` of LAMMPS's ``coeff_restitution`` (non-Hooke): ``-sqrt(5) ln e / sqrt(pi^2 +
    ln^2 e)``, in its order of operations (0 for ``e = 1``)."""
    lc = math.log(e)
    beta = -SQRT_3_2 * TWO_SQRT_5_6 * lc
    return beta / math.sqrt(math.pi * math.pi + lc * lc)


@lru_cache(maxsize=64)
def scaled_collision(beta: float) -> tuple[float, float, float]:
    """The head-on collision in the scaled variables of the module docstring, ``x'' =
    -x^(3/2) - beta x^(1/4) x'`` from ``x = 0, x' = 1``: ``(e, tau_c, x_max)`` -- the
    restitution (the exit speed), the contact time and the peak overlap, integrated with an
    adaptive Runge-Kutta (DOP853) to a relative tolerance of 1e-12 and the exit found as the
    root of ``x(tau) = 0``.  Exact for ``beta = 0``: ``e = 1``, ``x_max = (5/4)^(2/5)``."""
    from scipy.integrate import solve_ivp

    def rhs(_t, y):
        x = max(y[0], 0.0)
        return [y[1], -x ** 1.5 - beta * x ** 0.25 * y[1]]

    def out(_t, y):
        return y[0]
    out.terminal, out.direction = True, -1

    def turn(_t, y):
        return y[1]
    turn.direction = -1
    sol = solve_ivp(rhs, (0.0, 50.0), [1e-300, 1.0], method="DOP853", rtol=1e-12,
                    atol=1e-14, events=(out, turn), dense_output=False)
    if not sol.t_events[0].size:
        raise RuntimeError(f"hertz-mindlin: no rebound within 50 time units (beta = {beta})")
    tau_c = float(sol.t_events[0][0])
    e = -float(sol.y_events[0][0][1])
    x_max = float(sol.y_events[1][0][0]) if sol.t_events[1].size else 0.0
    return e, tau_c, x_max


@register
class HertzMindlin(ContactLaw):
    """``hertz-mindlin``: the sphere law of LAMMPS's ``pair granular`` on disks (module
    docstring).  Parameters: ``youngs_modulus`` ``E`` [Pa], ``poisson_ratio`` ``nu`` and
    ``restitution`` ``e`` (the ``[contact.material]`` table), ``mu`` and
    ``tangential_damping`` (``x_gamma_t``).  Nonlinear
    (:attr:`~lammpsgran.laws.base.ContactLaw.speed_dependent`): its contact time, peak
    overlap and stability mode depend on the pair's impact speed (``pair.speed``), its
    restitution does not."""

    name = "hertz-mindlin"
    about = ("Hertz normal force from [contact.material], Mindlin tangential stiffness with "
             "history and Coulomb friction, damping for the material's restitution (LAMMPS "
             "pair granular hertz/material + mindlin); the sphere law, on disks")
    parameters = (P.YOUNGS_MODULUS, P.POISSON_RATIO, P.RESTITUTION, P.MU, TANGENTIAL_DAMPING)
    #: photoelastic polyurethane (PSM-4-like: E ~ 4 MPa, nearly incompressible)
    example = {"material": {"youngs_modulus": 4.0e6, "poisson_ratio": 0.5,
                            "restitution": 0.9}, "mu": 0.28}
    speed_dependent = True
    curved = True
    contact_lever = True
    dump_writes_history = True

    # --------------------------------------------------------------- capabilities
    @property
    def rotates(self) -> bool:
        return self.mu > 0

    @property
    def history(self) -> bool:
        """The tangential displacement per contact (Mindlin's spring), where friction allows
        a tangential force (``mu > 0``)."""
        return self.mu > 0

    def no_torque_reason(self) -> str:
        return "" if self.rotates else "mu = 0"

    # --------------------------------------------------------------- constants
    @property
    def e_star(self) -> float:
        """``E* = E / (2 (1 - nu^2))`` [Pa]: the effective modulus of two disks of this
        material (:func:`effective_modulus`)."""
        return effective_modulus(self.youngs_modulus, self.poisson_ratio)

    @property
    def k(self) -> float:
        """``4/3 E*`` [Pa]: ``F_ne = k sqrt(R_eff) delta^(3/2)``."""
        return FOUR_THIRDS * self.e_star

    @property
    def k_t(self) -> float:
        """``8 G*`` [Pa]: Mindlin's tangential stiffness per contact radius."""
        return 8.0 * effective_shear_modulus(self.youngs_modulus, self.poisson_ratio)

    @property
    def beta(self) -> float:
        """The damping coefficient ``beta = -sqrt(5) ln e / sqrt(pi^2 + ln^2 e)`` of the
        restitution ``e`` (:func:`damping_coefficient`; 0 for ``e = 1``), dimensionless: the
        normal dashpot is ``eta_n = beta sqrt(m_eff F_ne / delta)``."""
        return damping_coefficient(self.restitution)

    def _scales(self, pair: Pair) -> tuple[float, float]:
        """``(D, T)``: the overlap [m] and time [s] units of an impact at ``pair.speed``: ``D
        = (v sqrt(m_eff / (k sqrt(R_eff))))^(4/5)``, ``T = D / v``."""
        p = as_pair(pair)
        if not (p.r_eff > 0 and p.speed > 0):
            raise ValueError("hertz-mindlin: a pair's collision needs its r_eff and its impact "
                             f"speed (got r_eff = {p.r_eff}, speed = {p.speed})")
        stiff = self.k * math.sqrt(p.r_eff) / p.m_eff
        d = (p.speed / math.sqrt(stiff)) ** 0.8
        return d, d / p.speed

    # --------------------------------------------------------------- collisions
    def collision(self, pair) -> tuple[float, float]:
        """``(e, t_c [s])`` of a head-on collision of ``pair`` at ``pair.speed``: ``e`` depends
        on the restitution parameter alone, ``t_c = tau_c(beta) D / v``, so ``t_c ~ v^(-1/5)``;
        undamped it is Hertz's ``t_c = 2.8683 (m_eff^2 / (R_eff E*^2 v))^(1/5)``."""
        e, tau_c, _ = scaled_collision(self.beta)
        d, t = self._scales(pair)
        return e, tau_c * t

    def contact_time(self, pair) -> float:
        """The duration ``t_c`` [s] of a head-on collision of ``pair`` at ``pair.speed``
        (the second element of :meth:`collision`: ``~ v^(-1/5)``); raises ValueError when the
        pair has no ``r_eff`` or no impact speed."""
        return self.collision(pair)[1]

    def restitution_at(self) -> float:
        """The restitution this law gives (any impact speed): close to ``restitution``."""
        return scaled_collision(self.beta)[0]

    def time_unit(self, pair) -> float:
        return self.contact_time(pair)

    def peak_overlap(self, pair) -> float:
        """The largest overlap [m] of a head-on impact at ``pair.speed`` (damped)."""
        _, _, x_max = scaled_collision(self.beta)
        return x_max * self._scales(pair)[0]

    def stability_mode(self, pair) -> tuple[float, float]:
        """The contact linearised at the peak overlap of an *undamped* impact at the pair's
        speed (the largest the overlap gets, so the stiffest the contact is): ``w^2 = dF/d
        delta / m_eff = (3/2) k sqrt(R_eff delta_max) / m_eff``, ``gamma = eta_n(delta_max) /
        m_eff``, ``delta_max = (5 m_eff v^2 / (4 k sqrt(R_eff)))^(2/5)`` (Hertz; Johnson sec.
        11.4).  A faster impact, a stiffer contact: the scene's impact speed
        (:func:`lammpsgran.plan.impact_speed`) bounds what its collisions reach."""
        p = as_pair(pair)
        if not (p.r_eff > 0 and p.speed > 0):
            raise ValueError("hertz-mindlin: the stability mode needs the pair's r_eff and "
                             f"impact speed (got r_eff = {p.r_eff}, speed = {p.speed})")
        ks = self.k * math.sqrt(p.r_eff)
        dmax = (5.0 * p.m_eff * p.speed ** 2 / (4.0 * ks)) ** 0.4
        w = math.sqrt(1.5 * ks * math.sqrt(dmax) / p.m_eff)
        gamma = self.beta * math.sqrt(ks * math.sqrt(dmax) / p.m_eff)
        return w, gamma

    def collision_accel(self, pair):
        """The closed form of the 1-D model: ``x'' = -(k sqrt(R_eff) x^(3/2) + beta sqrt(m_eff
        k sqrt(R_eff) x^(1/2)) u) / m_eff`` for ``x > 0`` (the normal force of
        :meth:`pair_force` on a head-on pair; ``tests/laws`` checks the two agree)."""
        p = as_pair(pair)
        ks, m, beta = self.k * math.sqrt(p.r_eff), p.m_eff, self.beta

        def accel(x, u):
            xp = np.maximum(x, 0.0)
            fne = ks * xp * np.sqrt(xp)
            eta = beta * np.sqrt(m * ks * np.sqrt(xp))
            return np.where(x > 0, -(fne + eta * u) / m, 0.0)
        return accel

    def summary(self) -> str:
        return (f"hertz-mindlin E = {self.youngs_modulus:g} Pa, nu = {self.poisson_ratio:g}, "
                f"e = {self.restitution:g}, mu = {self.mu:g}, x_gamma_t = "
                f"{self.tangential_damping:g}")

    # --------------------------------------------------------------- NumPy force
    def contact_kinematics(self, d, rsq, radsum, vr, wsum, meff, r_eff):
        """pair granular's view of a contact
        (:func:`~lammpsgran.laws.contact.granular_kinematics`)."""
        return granular_kinematics(d, rsq, radsum, vr, wsum, meff, r_eff)

    def elastic_energy(self, overlap, r_eff):
        """``(2/5) k sqrt(R_eff) delta^(5/2)`` [J]."""
        return 0.4 * self.k * np.sqrt(r_eff) * overlap * overlap * np.sqrt(overlap)

    def elastic_ccel(self, overlap, rinv, r_eff):
        a = np.sqrt(overlap * r_eff)
        return self.k * a * overlap * rinv

    def pair_force(self, k, history=None, dt: float = 0.0, update: bool = False):
        """LAMMPS ``pair granular`` with ``hertz/material``, ``coeff_restitution`` and
        ``mindlin``, on M contacts (``k`` from :meth:`contact_kinematics`).  In its order:

        1. ``a = sqrt(delta R_eff)``, ``F_ne = (k a) delta``, ``eta_n = beta sqrt(max(0, m_eff
           F_ne / delta))``, ``F_n = F_ne - eta_n v_nn``;
        2. ``F_scrit = |F_n| mu``, ``k_s = k_t a``, ``eta_t = x_gamma_t eta_n``;
        3. if ``update`` (not in a run's setup nor in ``single()``): where ``|h . n| k_s >
           1e-10 F_scrit`` the history is turned into the tangent plane keeping its length,
           ``h <- (h - (h.n) n) |h| / |h - (h.n) n|``; then ``h += dt v_tr``;
        4. ``f_s = -eta_t v_tr - k_s h``;
        5. Coulomb: where ``|f_s| > F_scrit``: if ``|h| != 0``, ``h = -(F_scrit f_s / |f_s| +
           eta_t v_tr) / k_s`` and ``f_s`` scaled to ``F_scrit``; else ``f_s = 0``.

        Returns ``(ccel = F_n / r, fs1, fs2, h)``."""
        r_eff = k.r_eff
        delta = k.overlap
        a = np.sqrt(delta * r_eff)
        fne = self.k * a * delta
        q = np.maximum(0.0, k.meff * fne / delta)
        eta = self.beta * np.sqrt(q)
        fn = fne - eta * k.vnn
        ccel = fn * k.rinv
        if history is None:                 # mu = 0: no tangential force
            zero = np.zeros_like(ccel)
            return ccel, zero, zero.copy(), None
        fscrit = np.abs(fn) * self.mu
        ks = self.k_t * a
        fs1, fs2, h = history_spring(k, history, ks, self.tangential_damping * eta, fscrit,
                                     dt, update)
        return ccel, fs1, fs2, h

    def pair_torque(self, k, fs1, fs2):
        return contact_point_torque(k, fs1, fs2)
