"""Contact laws: their parameters and the physics of a single binary collision.

Four laws, one dataclass (:class:`ContactLaw`).  Conventions (all SI):

* ``delta = r_i + r_j - |x_i - x_j|`` is the overlap [m]; ``v_n`` the normal approach rate
  ``d(delta)/dt`` [m/s]; ``m_eff = m_i m_j / (m_i + m_j)``, or ``m_i`` when ``j`` is a frozen
  wall disk (LAMMPS's ``fix freeze`` rule, see :mod:`lammpsgran.system`).

``hooke`` -- LAMMPS ``pair gran/hooke`` (Silbert et al., PRE 64, 051302 (2001))
    ``F_n = kn delta + m_eff gamma_n v_n`` (damping in both phases, may turn slightly
    attractive at the end of a contact), ``F_t = -min(mu |F_n|, m_eff gamma_t |v_t|) t_hat``
    (viscous slip capped by Coulomb; ``kt`` is unused).
``cundall-strack`` -- LAMMPS ``pair gran/hooke/history`` (Cundall & Strack, Geotechnique 29,
    47 (1979)).  Same normal force; the tangential force is a spring on the accumulated
    tangential displacement plus a dashpot, ``F_t = -(kt xi + m_eff gamma_t v_t)``, rescaled to
    ``mu |F_n|`` when it exceeds it (the spring history is rescaled with it).
``ciamarra`` -- seed report eq. 11-12 (Ciamarra et al., PRL 92, 194301 (2004)).
    ``F_n = kn delta + m_eff gamma_n v_n H(v_n)``: normal damping acts only while the disks
    approach (``v_n = d(delta)/dt > 0``).  The report writes ``+ m gamma_n |v_i^n|
    delta(v_i^n)`` along ``n_ij`` (pointing from j to i), ``delta`` being its name for the
    Heaviside function and ``v_i^n = v_i . n_ij``.  Read literally, that term is on while
    ``v_i . n_ij > 0``, i.e. while the disks *separate*, and it pushes them further apart: it
    would feed energy in, never dissipate.  We read it as a dashpot that resists compression
    only: on while approaching, off while separating, so the normal force is never attractive
    and the law dissipates (``F_n v_n >= kn delta v_n`` on loading, ``=`` on unloading).
    ``tests/test_reference_analytic.py`` checks the restitution this reading gives.  Shear ``F_t = min(m_eff gamma_s |v_s|, mu |F_n|)`` opposing
    the slip velocity, where -- unlike the report's ``v_i . s + theta_i' R_i``, which uses disk
    *i*'s velocity alone -- ``v_s`` is the *relative* tangential velocity of the two surfaces at
    the contact point (Galilean invariance demands it).
    LAMMPS has no loading-only damping; the deck maps the law onto ``gran/hooke`` with the
    normal damping :func:`hooke_gamma_for_restitution` that gives the same coefficient of
    restitution for the scene's typical pair (:func:`ciamarra_to_hooke`).
``lennard-jones`` -- LAMMPS ``pair lj/cut``:
    ``U = 4 eps ((sigma/r)^12 - (sigma/r)^6)`` for ``r < cutoff``, unshifted; no torque.

Seed constants (report section 2.2.2, from Ciamarra et al.): ``k = 3.2e3 kg/s^2``,
``gamma_n = 1e4 1/s``, ``gamma_s = 8e3 1/s``, ``mu = 0.28``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, asdict

MODELS = ("lennard-jones", "hooke", "ciamarra", "cundall-strack")
HOOKE_FAMILY = ("hooke", "ciamarra", "cundall-strack")

# Seed report section 2.2.2 (Ciamarra et al. 2004).
SEED_KN = 3.2e3        # kg/s^2 = N/m
SEED_GAMMA_N = 1.0e4   # 1/s
SEED_GAMMA_S = 8.0e3   # 1/s
SEED_MU = 0.28


@dataclass
class ContactLaw:
    """Parameters of one contact law, SI units.

    model : one of :data:`MODELS`.
    kn : normal stiffness [N/m].  kt : tangential stiffness [N/m] (cundall-strack only).
    gamma_n : normal damping rate [1/s] (force = m_eff gamma_n v_n).
    gamma_t : tangential damping rate [1/s] (``gamma_s`` of the seed).
    mu : Coulomb friction coefficient [-].
    epsilon : LJ well depth [J].  sigma : LJ length [m].  cutoff : LJ cutoff distance [m].
    lammps_gamma_n : ciamarra only -- the ``gran/hooke`` damping the deck uses instead of the
        loading-only law (same restitution for the reference pair); 0 otherwise.
    """

    model: str
    kn: float = 0.0
    kt: float = 0.0
    gamma_n: float = 0.0
    gamma_t: float = 0.0
    mu: float = 0.0
    epsilon: float = 0.0
    sigma: float = 0.0
    cutoff: float = 0.0
    lammps_gamma_n: float = 0.0

    @property
    def is_granular(self) -> bool:
        return self.model in HOOKE_FAMILY

    @property
    def has_history(self) -> bool:
        return self.model == "cundall-strack"

    @property
    def has_torque(self) -> bool:
        """True when contacts can exert torque (tangential forces exist): friction, and a
        tangential dashpot or (Cundall-Strack only: hooke ignores ``kt``) a spring."""
        if not self.is_granular or self.mu == 0:
            return False
        return self.gamma_t > 0 or (self.has_history and self.kt > 0)

    def to_dict(self) -> dict:
        return asdict(self)


# ---------------------------------------------------------------------------- collisions
def natural_frequency(kn: float, m_eff: float) -> float:
    """Undamped contact frequency ``w0 = sqrt(kn / m_eff)`` [rad/s]."""
    return math.sqrt(kn / m_eff)


def hooke_collision(kn: float, gamma_n: float, m_eff: float) -> tuple[float, float]:
    """Restitution and contact time of a head-on ``gran/hooke`` collision.

    ``m_eff delta'' + m_eff gamma_n delta' + kn delta = 0`` from ``delta = 0, delta' = v0``.
    Underdamped (``gamma_n / 2 < w0``): ``delta = v0/w_d exp(-gamma_n t/2) sin(w_d t)`` with
    ``w_d = sqrt(w0^2 - gamma_n^2/4)``; the disks part when ``delta`` returns to zero at
    ``t_c = pi / w_d`` (LAMMPS drops the contact when ``r >= r_i + r_j``, the force being
    slightly attractive just before), so ``e = -delta'(t_c)/v0 = exp(-gamma_n t_c / 2)``.
    Overdamped: ``delta`` never returns to zero -- the disks stick (``e = 0``, ``t_c = inf``).

    Returns ``(e, t_c)`` [-, s].
    """
    w0sq = kn / m_eff
    disc = w0sq - 0.25 * gamma_n**2
    if disc <= 0:
        return 0.0, math.inf
    wd = math.sqrt(disc)
    tc = math.pi / wd
    return math.exp(-0.5 * gamma_n * tc), tc


def ciamarra_collision(kn: float, gamma_n: float, m_eff: float) -> tuple[float, float]:
    """Restitution and contact time of a head-on collision under the exact Ciamarra law.

    Damping acts only while ``delta' > 0``.  *Loading* is a damped oscillator from
    ``delta = 0, delta' = v0`` up to the turning point ``t1`` where ``delta' = 0`` and
    ``delta = delta_max``; *unloading* is undamped, so energy ``kn delta_max^2 / 2`` comes back
    in full: ``e = w0 delta_max / v0`` and the unloading lasts a quarter period ``pi/(2 w0)``.

    * underdamped, ``gamma_n/2 < w0``: ``t1 = atan2(2 w_d, gamma_n) / w_d`` and
      ``delta_max = (v0/w0) exp(-gamma_n t1 / 2)``, so ``e = exp(-gamma_n t1 / 2)``;
    * critical, ``gamma_n/2 = w0``: ``delta = v0 t exp(-w0 t)``, ``t1 = 1/w0``, ``e = exp(-1)``;
    * overdamped, ``gamma_n/2 > w0``: with ``s = sqrt(gamma_n^2/4 - w0^2)``,
      ``r± = -gamma_n/2 ± s``, ``delta = v0/(2 s) (exp(r+ t) - exp(r- t))``, the turning point
      ``t1 = ln(r-/r+) / (2 s)`` is finite, so the disks always rebound:
      ``e = w0 delta(t1) / v0``.  (Damping in both phases would make them stick here.)

    Returns ``(e, t_c = t1 + pi/(2 w0))``.
    """
    w0 = natural_frequency(kn, m_eff)
    half = 0.5 * gamma_n
    if abs(half - w0) <= 1e-12 * w0:
        t1 = 1.0 / w0
        e = math.exp(-1.0)
    elif half < w0:
        wd = math.sqrt(w0 * w0 - half * half)
        t1 = math.atan2(2.0 * wd, gamma_n) / wd
        e = math.exp(-half * t1)
    else:
        s = math.sqrt(half * half - w0 * w0)
        rp, rm = -half + s, -half - s
        t1 = math.log(rm / rp) / (2.0 * s)
        # delta(t1) / v0 computed as exp(rp t1) (1 - exp(-2 s t1)) / (2 s) to avoid cancellation.
        dmax_over_v0 = math.exp(rp * t1) * (-math.expm1(-2.0 * s * t1)) / (2.0 * s)
        e = w0 * dmax_over_v0
    return e, t1 + 0.5 * math.pi / w0


def hooke_gamma_for_restitution(kn: float, m_eff: float, e: float) -> float:
    """The ``gran/hooke`` damping rate [1/s] whose restitution is ``e`` for this ``m_eff``.

    Inverting ``e = exp(-pi gamma / (2 w_d))``, ``w_d = sqrt(w0^2 - gamma^2/4)``, with
    ``L = -ln e``: ``gamma = 2 w0 L / sqrt(pi^2 + L^2)`` (always underdamped for ``e > 0``).
    """
    if not 0.0 < e <= 1.0:
        raise ValueError(f"restitution must be in (0, 1], got {e!r}")
    lg = -math.log(e)
    return 2.0 * natural_frequency(kn, m_eff) * lg / math.sqrt(math.pi**2 + lg**2)


def ciamarra_to_hooke(kn: float, gamma_n: float, m_eff: float) -> dict:
    """Map the loading-only Ciamarra damping onto ``gran/hooke`` for a reference ``m_eff``.

    Returns a dict for the manifest: the reference ``m_eff``, the exact law's restitution and
    contact time, the equivalent ``gamma_n`` and the Hooke contact time it implies.
    """
    e, tc = ciamarra_collision(kn, gamma_n, m_eff)
    g = hooke_gamma_for_restitution(kn, m_eff, e)
    e_h, tc_h = hooke_collision(kn, g, m_eff)
    return {
        "reference_m_eff": m_eff,
        "ciamarra_gamma_n": gamma_n,
        "restitution": e,
        "ciamarra_contact_time": tc,
        "hooke_gamma_n": g,
        "hooke_restitution": e_h,
        "hooke_contact_time": tc_h,
        "derivation": (
            "Exact law: damping only while approaching; e = w0*delta_max/v0 from the loading "
            "phase (see lammpsgran.contact.ciamarra_collision). gran/hooke damps both phases: "
            "e = exp(-pi*g/(2*w_d)), so g = 2*w0*L/sqrt(pi^2+L^2), L = -ln(e), "
            "w0 = sqrt(kn/m_eff), for the reference pair m_eff. Other pairs (other masses, "
            "wall contacts with m_eff = m) get a slightly different restitution."
        ),
    }


def contact_time(law: ContactLaw, m_eff: float) -> float:
    """Duration [s] of a head-on collision for the Hooke family (pi/w0 if it would stick)."""
    if law.model == "ciamarra":
        return ciamarra_collision(law.kn, law.gamma_n, m_eff)[1]
    e, tc = hooke_collision(law.kn, law.gamma_n, m_eff)
    return tc if math.isfinite(tc) else math.pi / natural_frequency(law.kn, m_eff)


def restitution(law: ContactLaw, m_eff: float) -> float:
    if law.model == "ciamarra":
        return ciamarra_collision(law.kn, law.gamma_n, m_eff)[0]
    return hooke_collision(law.kn, law.gamma_n, m_eff)[0]


# ------------------------------------------------------------------------------ LJ
def lj_force(r, epsilon: float, sigma: float):
    """Magnitude of the LJ force [N] at distance r (positive = repulsive), seed eq. 9."""
    sr6 = (sigma / r) ** 6
    return 24.0 * epsilon * (2.0 * sr6 * sr6 - sr6) / r


def lj_stiffness(r, epsilon: float, sigma: float):
    """``U''(r)`` [N/m]: ``(24 eps / r^2) (26 (s/r)^12 - 7 (s/r)^6)``."""
    sr6 = (sigma / r) ** 6
    return 24.0 * epsilon * (26.0 * sr6 * sr6 - 7.0 * sr6) / r**2
