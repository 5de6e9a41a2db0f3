"""Choosing dt: ``run.dt = "auto"`` picks the largest step that meets ``run.accuracy``.

The error measure is the one a granular user feels first: **the energy a head-on collision
of the scene's stiffest pair (the smallest ``m_eff``) wrongly keeps or loses**, as a fraction
of its kinetic energy: ``|<e_dt^2> - e^2|``, where ``e`` is the law's exact restitution and
``<e_dt^2>`` the mean, over the phase at which the contact starts between two steps, of the
squared restitution the very integrator the engines run produces.  (In a flow that phase is
uniformly random, so the mean is the expected error per collision; the worst phase is about
three times worse.)  A collision integrated with too large a step dissipates the wrong energy;
nothing else in a dilute or sheared flow is as sensitive.  For Lennard-Jones (conservative, ``e = 1``) it is the relative energy error
of a head-on collision at twice the scene's rms speed (or of the small oscillation about the
potential minimum when nothing moves).

The integrator (LAMMPS ``fix nve/sphere``, ``fix nve``; the NumPy engine mirrors it): velocity
Verlet, forces evaluated at ``x(t+dt)`` with the *half-step* velocity ``v(t+dt/2)`` (damping
uses it), the contact force present only while the disks overlap.  Where the contact starts
between two steps matters, so the error is the worst over :data:`PHASES` onset phases.

``dt = SAFETY * dt_acc``, with ``SAFETY = 0.8``, never more than ``t_c / 10``
(:data:`MIN_STEPS_PER_CONTACT`) nor half the linear stability bound (:func:`stability_bound`).
"""

from __future__ import annotations

import math

import numpy as np

from lammpsgran.laws import ContactLaw
from lammpsgran.laws.collision import hooke_collision
from lammpsgran.laws.lennard_jones import lj_force

SAFETY = 0.8
PHASES = 16
MIN_STEPS_PER_CONTACT = 10   # below ~10 steps a contact's force history is a caricature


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


def stability_bound(kn: float, gamma_n: float, m_eff: float) -> float:
    """:func:`verlet_bound` of a contact: ``w^2 = kn / m_eff``, ``gamma = gamma_n``."""
    return verlet_bound(math.sqrt(kn / m_eff), gamma_n)


def law_bound(law: ContactLaw, m_eff: float) -> float:
    """The linear stability bound [s] of ``law`` as integrated, for a pair of ``m_eff`` [kg]:
    :func:`verlet_bound` of the law's mode
    (:meth:`~lammpsgran.laws.base.ContactLaw.stability_mode`)."""
    w, g = law.stability_mode(m_eff)
    return 2.0 / w if g == 0 else verlet_bound(w, g)


def collide(law: ContactLaw, m_eff: float, v0: float, dt: float, *,
            phases: int = PHASES, r0: float = 0.0) -> dict:
    """Integrate head-on collisions of one pair for ``phases`` onset phases at once.

    Returns the restitution ``e`` (per phase), the contact time counted in steps ``tc``, the
    peak overlap and the relative energy error (Lennard-Jones).  Hooke family: the overlap
    ``delta`` starts at ``-v0 dt phi``, ``phi`` in (0, 1]; Lennard-Jones: the separation starts
    at ``cutoff`` moving in at ``v0`` (``r0`` > 0: released at rest from ``r0``).
    """
    phi = (np.arange(phases) + 1.0) / phases
    if law.is_granular:
        return _collide_granular(law, m_eff, v0, dt, phi)
    return _collide_lj(law, m_eff, v0, dt, phi, r0)


def _collide_granular(law, m_eff, v0, dt, phi):
    # the law as given: pass law.as_run_by(engine) for what an engine integrates
    kn, gamma, loading_only = law.kn, law.gamma_n, law.loading_only
    x = -v0 * dt * phi            # overlap delta (negative: apart)
    u = np.full_like(phi, v0)     # approach rate d(delta)/dt, full step
    def accel(x, uh):
        damp = gamma * uh
        if loading_only:
            damp = np.where(uh > 0, damp, 0.0)
        return np.where(x > 0, -(kn / m_eff) * x - damp, 0.0)
    a = np.zeros_like(phi)
    steps_in = np.zeros(len(phi))
    peak = np.zeros(len(phi))
    w0 = math.sqrt(kn / m_eff)
    n_max = int(20 * math.pi / (w0 * dt)) + 50
    done = np.zeros(len(phi), bool)
    for _ in range(n_max):
        uh = u + 0.5 * dt * a
        x = x + dt * uh
        a = accel(x, uh)
        u = uh + 0.5 * dt * a
        inside = x > 0
        steps_in += inside & ~done
        peak = np.maximum(peak, x)
        done |= (~inside) & (steps_in > 0)
        if done.all():
            break
    return {"e": -u / v0, "tc": steps_in * dt, "peak": peak}


def _collide_lj(law, m_eff, v0, dt, phi, r0):
    eps, sig, rc = law.epsilon, law.sigma, law.cutoff

    def force(r):   # on the coordinate r (repulsive positive)
        return np.where(r < rc, lj_force(np.maximum(r, 1e-3 * sig), eps, sig), 0.0)

    u_rc = 4 * eps * ((sig / rc) ** 12 - (sig / rc) ** 6)

    def energy(r, u):
        # shifted by U(rc): lj/cut's energy jumps there by U(rc) (its force does not), which
        # is no error of the integration
        sr6 = (sig / np.maximum(r, 1e-3 * sig)) ** 6
        return 0.5 * m_eff * u**2 + np.where(r < rc, 4 * eps * (sr6 * sr6 - sr6) - u_rc, 0.0)

    if r0 > 0:
        r = np.full_like(phi, r0)
        u = np.zeros_like(phi)
        n_steps = int(20 * law.time_unit(m_eff) / dt) + 10   # 20 periods
    else:
        r = rc - v0 * dt * phi + 1e-12
        u = np.full_like(phi, -v0)
        n_steps = int(4 * rc / (v0 * dt)) + 10
    e0 = energy(r, u)
    a = force(r) / m_eff
    worst = np.zeros_like(phi)
    for _ in range(n_steps):
        uh = u + 0.5 * dt * a
        r = r + dt * uh
        a = force(r) / m_eff
        u = uh + 0.5 * dt * a
        worst = np.maximum(worst, np.abs(energy(r, u) - e0))
        if r0 <= 0 and np.all(r > rc):
            break
    scale = np.maximum(np.abs(e0), 0.5 * m_eff * v0**2) if r0 <= 0 else \
        np.maximum(np.abs(e0 + eps), 1e-300)   # oscillation energy above the well's bottom
    return {"energy_error": worst / scale, "e": np.ones_like(phi)}


def collision_error(law: ContactLaw, m_eff: float, v0: float, dt: float, *,
                    engine: str = "lammps", **kw) -> float:
    """The error measure of ``run.accuracy`` at this dt (see the module docstring).  Each
    engine's own integrator-and-law is measured: a law LAMMPS lacks runs there as its mapping
    (:meth:`~lammpsgran.laws.base.ContactLaw.as_run_by`); ``engine="both"``: the worse."""
    if law.is_granular:
        engines = ("lammps", "numpy") if engine == "both" else (engine,)
        errs = []
        for name in engines:
            run = law.as_run_by(name)
            res = collide(run, m_eff, v0, dt)
            e_th = run.restitution(m_eff)
            errs.append(abs(float(np.mean(res["e"] ** 2)) - e_th**2))
        return max(errs)
    return float(np.max(collide(law, m_eff, v0, dt, **kw)["energy_error"]))


def peak_error(law: ContactLaw, m_eff: float, dt: float, engine: str = "lammps") -> float:
    """Mean relative error of the peak overlap (hence peak contact force) of a head-on
    collision at this dt, over onset phases (reported beside the chosen dt)."""
    run = law.as_run_by(engine)
    tc = law.contact_time(m_eff) if law.is_granular else dt
    fine = collide(run, m_eff, 1.0, tc / 4000)["peak"].max()
    coarse = collide(run, m_eff, 1.0, dt)["peak"]
    return float(np.mean(np.abs(coarse - fine)) / fine)


def _dashpot_contact_time(kn: float, gamma: float, m_eff: float) -> float:
    """Contact time [s] of a spring-dashpot damped in both phases (``pi/w0`` if it sticks)."""
    tc = hooke_collision(kn, gamma, m_eff)[1]
    return tc if math.isfinite(tc) else math.pi / math.sqrt(kn / m_eff)


def accurate_dt(law: ContactLaw, m_eff: float, accuracy: float, v_typ: float = 0.0,
                engine: str = "lammps") -> dict:
    """The largest dt whose collision error is <= ``accuracy`` (bisection on a log scale), the
    error it gives, the safety factor, and the chosen dt."""
    # a law LAMMPS runs as a mapping (ciamarra) is bounded by both forms: the exact law's
    # damping and contact, and the mapping's
    forms = [law, law.as_run_by("lammps")]
    if law.is_granular:
        gammas = sorted({f.gamma_n for f in forms})
        bound = min(stability_bound(law.kn, g, m_eff) for g in gammas)
        tc = min([f.contact_time(m_eff) for f in forms]
                 + [_dashpot_contact_time(law.kn, g, m_eff) for g in gammas])
        v0 = 1.0   # linear law: the restitution does not depend on the speed
        kw: dict = {}
        lo, hi = tc / 2000, min(tc / MIN_STEPS_PER_CONTACT, 0.99 * bound)
        unit = tc
    else:
        bound = law_bound(law, m_eff)
        unit = law.time_unit(m_eff)
        v0 = max(2 * v_typ, 0.0)
        kw = {} if v0 > 0 else {"r0": 0.99 * law.r_min}
        v0 = v0 or 1.0
        lo, hi = unit / 5000, 0.99 * bound
    err = lambda dt: collision_error(law, m_eff, v0, dt, engine=engine, **kw)  # noqa: E731
    if err(hi) <= accuracy:
        dt_acc = hi
    else:
        # walk down from hi by halves (cheap: large steps first), then bisect the bracket
        lo = hi / 2
        while err(lo) > accuracy and lo > hi / 4096:
            hi, lo = lo, lo / 2
        for _ in range(30):
            mid = math.sqrt(lo * hi)
            if err(mid) <= accuracy:
                lo = mid
            else:
                hi = mid
            if hi / lo < 1.01:
                break
        dt_acc = lo
    dt = min(SAFETY * dt_acc, 0.5 * bound)
    for _ in range(20):   # the error is not quite monotone in dt: make sure the pick meets it
        if err(dt) <= accuracy:
            break
        dt *= 0.8
    extra = {"peak_force_error_at_dt": peak_error(law, m_eff, dt, engine),
             "steps_per_contact": unit / dt} if law.is_granular else {}
    return {"dt": dt, "dt_accuracy": dt_acc, "error_at_dt": err(dt), "accuracy": accuracy,
            **extra,
            "safety": SAFETY, "stability_bound": bound, "time_unit": unit,
            "rule": (f"largest dt whose collision energy error |<e^2> - e^2| <= {accuracy:g} "
                     f"for the stiffest pair "
                     f"(m_eff = {m_eff:.4g} kg), x {SAFETY}" if law.is_granular else
                     f"largest dt with collision energy error <= {accuracy:g}, x {SAFETY}")}
