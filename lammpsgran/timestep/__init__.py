"""Choosing dt: ``run.dt = "auto"`` picks the largest step whose errors stay within
``run.accuracy``; the stability bound of every integrator the engines run.

What ``run.accuracy`` bounds
----------------------------
A **relative error bound on named observables of the scene's stiffest contact** (the pair
with the smallest ``m_eff``), **for the worst onset phase**, as integrated **by the engine and
integrator that run**:

* A touching law (:attr:`~lammpsgran.laws.ContactLaw.touching`): the restitution ``e`` and
  the contact duration ``t_c`` of a head-on collision, ``|e_dt / e - 1| <= accuracy`` and
  ``|t_c,dt / t_c - 1| <= accuracy``, where ``e, t_c`` are the exact values of the law, from
  the law's own 1-D collision model
  (:meth:`~lammpsgran.laws.base.ContactLaw.collision_accel`, derived from its NumPy force or
  a closed form checked against it; every law runs exactly in both engines -- ciamarra in
  LAMMPS as the ``gran/ciamarra`` plugin; where the plugin cannot be built, LAMMPS runs its
  fallback at this dt and the fallback's departure from the law is the warning in
  ``notes.lammps_plugin``).  ``t_c,dt`` is the time between the crossings of zero overlap
  of the incoming and the outgoing free-flight lines -- the delay a collision imposes on the
  trajectories, which does not depend on where the dump frames fall.  A law whose collision
  depends on the impact speed (Hertz) is measured at the scene's impact speed
  (:func:`lammpsgran.plan.impact_speed`, carried by the :class:`~lammpsgran.laws.Pair`).
* A potential (Lennard-Jones, ``e = 1``): the energy error of a head-on collision at the
  impact speed, ``max_t |E(t) - E0| / KE0`` (or of the small oscillation about ``r_min``
  when nothing moves), over the whole collision, with the law's own 1-D model
  (:meth:`~lammpsgran.laws.lennard_jones.LennardJones.collision_accel` and
  ``collision_energy``).

**The onset phase.**  A contact starts at a random instant between two steps; because a
dashpot's force jumps at first contact, the discrete result depends on that instant (LAMMPS's
own dem01-hooke-2d case gives e = 0.50043 or 0.49621 for initial gaps one ulp apart).  The
collision is integrated for :data:`PHASES` onset phases at once: the initial overlap is
``-v0 dt (1 + phi)`` with ``phi = (k + 1/2) / PHASES``, which is the same as shifting the
initial gap by fractions of ``v0 dt``; the *worst* phase counts.  The pick is then verified with
:data:`VERIFY_PHASES` phases (shrunk by 0.9 until it meets the bound there too).

``dt = SAFETY * dt_acc`` (``SAFETY = 0.8``), never more than ``t_c / 10``
(:data:`MIN_STEPS_PER_CONTACT`) nor half the integrator's linear stability bound.

Integrators and their bounds
----------------------------
Each integrator is one file of :mod:`lammpsgran.integrators` (``run.integrator``; LAMMPS runs
those with ``Integrator.lammps`` set, velocity Verlet).  Each bound is for the linear contact
``x'' = -w^2 x - gamma x'`` (the law's :meth:`~lammpsgran.laws.ContactLaw.stability_mode`:
``w^2 = kn/m_eff``, ``gamma = gamma_n`` for the linear laws; for Hertz the tangent stiffness
at the peak overlap of the impact), derived in the integrator's docstring, and checked against the one-step map's spectral radius
(:func:`amplification`) in the tests.  The one-dimensional collision model (:func:`collide`)
applies each integrator's own ``run_1d`` -- the scheme as the engine steps a pair (the tests
run both and compare).  The functions here take the integrator the engine runs: which one
that is, is the engines' business (``engine.runs(integrator)``); they do not depend on the
engine (every law runs exactly on both).
"""

from __future__ import annotations

import math

import numpy as np

from lammpsgran import integrators
from lammpsgran.integrators import DEFAULT as DEFAULT_INTEGRATOR
from lammpsgran.integrators.midpoint import midpoint_bound  # noqa: F401  (re-exported)
from lammpsgran.integrators.predictor_corrector import (  # noqa: F401  (re-exported)
    onset_exit_correction, predictor_corrector_bound)
from lammpsgran.integrators.verlet import verlet_bound  # noqa: F401  (re-exported)
from lammpsgran.errors import InputError
from lammpsgran.laws import ContactLaw, Pair, as_pair

SAFETY = 0.8
PHASES = 64           # onset phases of the search
VERIFY_PHASES = 256   # onset phases the pick is checked with
MIN_STEPS_PER_CONTACT = 10   # below ~10 steps a contact's force history is a caricature


# ---------------------------------------------------------------------------- bounds
# Each integrator's bound, formula and one-step map live in its own file
# (lammpsgran/integrators/); these look them up by name.
def integrator_bound(integrator: str, w: float, gamma: float = 0.0) -> float:
    """The linear stability bound [s] of ``integrator`` (a registered ``run.integrator``)."""
    return integrators.integrator(integrator).bound(w, gamma)


def amplification(integrator: str, w: float, gamma: float, h: float) -> float:
    """Spectral radius of ``integrator``'s one-step map for the linear contact; ``> 1`` is
    unstable (:meth:`~lammpsgran.integrators.base.Integrator.amplification`)."""
    return integrators.integrator(integrator).amplification(w, gamma, h)


def stability_bound(kn: float, gamma_n: float, m_eff: float) -> float:
    """:func:`verlet_bound` of a contact: ``w^2 = kn / m_eff``, ``gamma = gamma_n``."""
    return verlet_bound(math.sqrt(kn / m_eff), gamma_n)


def law_bound(law: ContactLaw, pair: "Pair | float",
              integrator: str = DEFAULT_INTEGRATOR) -> float:
    """The linear stability bound [s] of ``law`` as integrated by ``integrator``, for
    ``pair`` (a :class:`~lammpsgran.laws.Pair`, or its ``m_eff`` [kg]): the law's mode
    (:meth:`~lammpsgran.laws.base.ContactLaw.stability_mode`) through the integrator's own
    :meth:`~lammpsgran.integrators.base.Integrator.law_bound` (0 where no damped step is
    stable)."""
    return integrators.integrator(integrator).law_bound(law, pair)[0]


# ------------------------------------------------------- one-dimensional collision model
def collide(law: ContactLaw, pair: "Pair | float", v0: float, dt: float, *,
            phases: int = PHASES, r0: float = 0.0,
            integrator: str = DEFAULT_INTEGRATOR) -> dict:
    """Integrate head-on collisions of one pair for ``phases`` onset phases at once.

    A touching law: the overlap starts at ``-v0 dt (1 + phi)``, ``phi = (k + 1/2)/phases``
    (contact starts in the second step).  Returns ``e`` (phases,) -- for the midpoint rule,
    whose outgoing velocity alternates between two values (its parasitic root), ``e`` and
    ``e_alt`` are the two --, ``tc`` (phases,) [s] (free-flight crossings, see the module
    docstring), ``peak`` overlap [m].  A potential: the separation starts at ``cutoff``
    moving in at ``v0`` (``r0 > 0``: released at rest from ``r0``); ``energy_error``
    (phases,).
    """
    integrators.integrator(integrator)
    phi = (np.arange(phases) + 0.5) / phases
    if law.touching:
        return _collide_touching(law, as_pair(pair), v0, dt, phi, integrator)
    return _collide_potential(law, as_pair(pair), v0, dt, phi, r0, integrator)


def _collide_touching(law, pair, v0, dt, phi, integrator):
    # the law's own collision model
    accel = law.collision_accel(pair)

    peak = np.zeros(len(phi))
    seen = np.zeros(len(phi), bool)
    out_steps = np.zeros(len(phi))

    def stop(x, u, xp, up):
        nonlocal peak, seen, out_steps
        peak = np.maximum(peak, x)
        seen |= x > 0
        out_steps = np.where(seen & (x <= 0) & (xp <= 0), out_steps + 1, 0)
        return bool(np.all(out_steps >= 2))

    # one whole free step before the contact step, as in any run (the midpoint rule's
    # starter step is then free flight, as in the engine)
    x0 = -v0 * dt * (phi + 1.0)
    # long enough for 10 contacts of the law's own duration (a pair that sticks never ends)
    t_unit = law.time_unit(Pair(pair.m_eff, pair.r_eff, v0))
    n_max = int(20 * t_unit / dt) + 50
    scheme = integrators.integrator(integrator)
    x, u, xp, up, n = scheme.run_1d(accel, lambda x: x, x0, np.full_like(phi, v0), dt,
                                    n_max, stop)
    t_in = dt * (phi + 1.0)         # exact: the free flight before contact is linear
    res = {"e": -u / v0, "peak": peak}
    # the outgoing free-flight line x + u (t - t_N) crosses zero at t_N - x/u (a pair still
    # in contact -- it stuck -- has no contact time)
    with np.errstate(divide="ignore", invalid="ignore"):
        t_n = n * dt
        res["tc"] = np.where(u < 0, t_n - x / u - t_in, np.inf)
        if scheme.alternates:    # the other parity class of a two-level scheme
            res["e_alt"] = -up / v0
            res["tc_alt"] = np.where(up < 0, t_n - dt - xp / up - t_in, np.inf)
    return res


def _collide_potential(law, pair, v0, dt, phi, r0, integrator):
    rc = law.cutoff
    accel = law.collision_accel(pair)     # on the separation r (repulsive positive)
    energy = law.collision_energy(pair)
    if r0 > 0:
        r = np.full_like(phi, r0)
        u = np.zeros_like(phi)
        n_steps = int(20 * law.time_unit(pair) / dt) + 10   # 20 periods
    else:
        r = rc - v0 * dt * phi + 1e-12
        u = np.full_like(phi, -v0)
        n_steps = int(4 * rc / (v0 * dt)) + 10
    e0 = energy(r, u)
    worst = np.zeros_like(phi)

    def stop(r, u, rp, up):
        nonlocal worst
        worst = np.maximum(worst, np.abs(energy(r, u) - e0))
        return r0 <= 0 and bool(np.all(r > rc) and np.all(rp > rc))

    integrators.integrator(integrator).run_1d(accel, lambda r: rc - r, r, u, dt, n_steps,
                                              stop)
    m_eff, eps = pair.m_eff, law.energy_scale()
    scale = np.maximum(np.abs(e0), 0.5 * m_eff * v0**2) if r0 <= 0 else \
        np.maximum(np.abs(e0 + eps), 1e-300)   # oscillation energy above the well's bottom
    return {"energy_error": worst / scale, "e": np.ones_like(phi)}


def collision_errors(law: ContactLaw, pair: "Pair | float", v0: float, dt: float, *,
                     integrator: str = DEFAULT_INTEGRATOR, phases: int = PHASES,
                     **kw) -> dict:
    """The worst-phase relative errors at this dt.  Returns ``{"restitution",
    "contact_time", "error" (the larger), "restitution_range" (min, max of e_dt/e - 1),
    "contact_time_range"}`` for a touching law, ``{"energy", "error"}`` for a potential.
    ``integrator`` is the one the engine runs (the caller checked
    ``engine.runs(integrator)``, :mod:`lammpsgran.engines`)."""
    pair = as_pair(pair)
    if not law.touching:
        err = float(np.max(collide(law, pair, v0, dt, phases=phases, integrator=integrator,
                                   **kw)["energy_error"]))
        return {"energy": err, "error": err}
    res = collide(law, pair, v0, dt, phases=phases, integrator=integrator)
    e_th, tc_th = law.collision(Pair(pair.m_eff, pair.r_eff, v0))
    es = [res["e"]] + ([res["e_alt"]] if "e_alt" in res else [])
    tcs = [res["tc"]] + ([res["tc_alt"]] if "tc_alt" in res else [])
    de = np.concatenate([(e - e_th) / e_th if e_th > 0 else e for e in es])
    if math.isfinite(tc_th):
        dtc = np.concatenate([t / tc_th - 1.0 for t in tcs])
    else:   # the pair sticks: no contact time to be off by
        dtc = np.zeros(1)
    de = np.where(np.isfinite(de), de, np.inf)
    dtc = np.where(np.isfinite(dtc), dtc, np.inf)
    re, rt = float(np.max(np.abs(de))), float(np.max(np.abs(dtc)))
    return {"restitution": re, "contact_time": rt, "error": max(re, rt),
            "restitution_range": [float(de.min()), float(de.max())],
            "contact_time_range": [float(dtc.min()), float(dtc.max())]}


def collision_error(law: ContactLaw, pair: "Pair | float", v0: float, dt: float, *,
                    integrator: str = DEFAULT_INTEGRATOR, **kw) -> float:
    """The error ``run.accuracy`` bounds at this dt (:func:`collision_errors`' ``error``)."""
    return collision_errors(law, pair, v0, dt, integrator=integrator, **kw)["error"]


def peak_error(law: ContactLaw, pair: "Pair | float", dt: float,
               integrator: str = DEFAULT_INTEGRATOR, v0: float = 1.0) -> float:
    """Worst relative error of the peak overlap (hence peak contact force) of a head-on
    collision at this dt and impact speed ``v0``, over onset phases (reported beside the
    chosen dt)."""
    pair = as_pair(pair)
    tc = law.time_unit(Pair(pair.m_eff, pair.r_eff, v0))
    fine = collide(law, pair, v0, tc / 4000, integrator=DEFAULT_INTEGRATOR)["peak"].max()
    coarse = collide(law, pair, v0, dt, integrator=integrator)["peak"]
    return float(np.max(np.abs(coarse - fine)) / fine)


class NoStableStep(InputError):
    """The integrator has no stable timestep for this law (the midpoint rule with damping)."""


def _no_stable_step(law, pair, integrator, g) -> NoStableStep:
    stable = [n for n, c in integrators.REGISTRY.items() if c.law_bound(law, pair)[0] > 0]
    return NoStableStep("run.integrator", integrator,
                        f"unstable for every dt with damping (gamma = {g:g} 1/s: the "
                        f"parasitic root of the seed's eq. 26 grows like exp(gamma t/2)); "
                        f"use {' or '.join(repr(n) for n in stable)}, or give run.dt "
                        f"to watch it fail")


def accurate_dt(law: ContactLaw, pair: "Pair | float", accuracy: float,
                integrator: str = DEFAULT_INTEGRATOR) -> dict:
    """The largest dt whose worst-phase errors are <= ``accuracy`` (walk down, then bisect on
    a log scale), times :data:`SAFETY`, verified with :data:`VERIFY_PHASES` phases, for
    ``pair`` at its impact speed (``pair.speed``; a linear law's errors do not depend on
    it).  Returns the chosen ``dt`` and what the manifest shows (``notes.dt_auto``): the
    predicted errors at that dt, the rule, the bound.  ``integrator``: the one the engine
    runs."""
    pair = as_pair(pair)
    scheme = integrators.integrator(integrator)
    bound, g, _ = scheme.law_bound(law, pair)
    if bound <= 0:
        raise _no_stable_step(law, pair, integrator, g)
    if law.touching:
        # a linear law's errors do not depend on the speed: 1 m/s; Hertz's do
        v0 = pair.speed if law.speed_dependent and pair.speed > 0 else 1.0
        tc = law.time_unit(Pair(pair.m_eff, pair.r_eff, v0))   # pi/w0 for a pair that sticks
        kw, unit = {}, tc
        hi = min(tc / MIN_STEPS_PER_CONTACT, 0.99 * bound)
    else:
        unit = law.time_unit(pair)
        v0 = max(pair.speed, 0.0)
        kw = {} if v0 > 0 else {"r0": 0.99 * law.r_min}
        v0 = v0 or 1.0
        hi = 0.99 * bound

    def errs(dt, phases=PHASES):
        return collision_errors(law, pair, v0, dt, integrator=integrator, phases=phases,
                                **kw)

    def err(dt, phases=PHASES):
        return errs(dt, phases)["error"]

    if err(hi) <= accuracy:
        dt_acc = hi
    else:
        # walk down from hi by halves (cheap: large steps first), then bisect the bracket
        lo = hi / 2
        while err(lo) > accuracy and lo > hi / 2**16:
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
    for _ in range(40):   # the error is not monotone in dt: make sure the pick meets it
        if err(dt, VERIFY_PHASES) <= accuracy:
            break
        dt *= 0.9
    final = errs(dt, VERIFY_PHASES)
    observables = ("restitution e", "contact time t_c") if law.touching else \
        ("collision energy",)
    at = f"m_eff = {pair.m_eff:.4g} kg" + (f", impact at {v0:.3g} m/s"
                                           if law.speed_dependent or not law.touching else "")
    out = {"dt": dt, "dt_accuracy": dt_acc, "accuracy": accuracy,
           "integrator": integrator, "m_eff": pair.m_eff, "impact_speed": v0,
           "observables": list(observables), "phases": VERIFY_PHASES,
           "predicted_errors": {k: v for k, v in final.items() if k != "error"},
           "error_at_dt": final["error"],
           "safety": SAFETY, "stability_bound": bound, "time_unit": unit,
           "steps_per_contact": unit / dt,
           "rule": (f"largest dt whose worst-phase relative errors of "
                    f"{' and '.join(observables)} are <= {accuracy:g} for the stiffest pair "
                    f"({at}, {integrator}), x {SAFETY}")}
    if law.touching:
        out["peak_force_error_at_dt"] = peak_error(law, pair, dt, integrator, v0)
    return out


# ------------------------------------------------------------------ the flow rule
#: ``run.dt_rule = "flow"``: dt = FLOW_FRACTION x the stability bound of the stiffest pair
#: (as integrated by the engine that runs).  Measured with ``lammpsgran converge couette
#: --replicas 4 --budget 200`` (``lammpsgran/data/flow-dt.json``, the exact law): at a budget
#: of 200 s of wall time the total error of 7 of its 8 judged observables is smallest at 1/8
#: of the bound, and the eighth's (the rattler fraction) is within 3% of its least (at
#: 1/16); the first ladder, with the gran/hooke mapping, chose 1/8 too.  See :func:`flow_dt`.
FLOW_FRACTION = 0.125
#: the flow dt never exceeds this fraction of the *measured* stability threshold (which a
#: dense packing can bring below the one-contact bound: a disk held by z contacts is stiffer;
#: the couette's lies between 0.77 and 0.90 of the linear bound, flow-dt.json "stability")
FLOW_MARGIN = 0.8


def flow_dt(law: ContactLaw, pair: "Pair | float", *,
            integrator: str = DEFAULT_INTEGRATOR, fraction: float = FLOW_FRACTION) -> dict:
    """``run.dt_rule = "flow"``: ``dt = fraction x`` the linear stability bound [s] of the
    stiffest pair (``pair``, a :class:`~lammpsgran.laws.Pair` or its ``m_eff`` [kg]) for the
    law and integrator (:func:`law_bound`).

    Why a fraction of the bound and not a collision's accuracy: a sustained flow's
    observables (pressure, coordination, profiles) are averages over many disks and many
    collisions whose run-to-run spread is 10-40% for runs of a few seconds; the
    per-collision rule keeps each restitution within 1% at the cost of 60-300 steps per
    contact.  ``lammpsgran converge`` measures, per observable, the systematic error of a
    dt ladder against its statistical error and picks the dt minimising
    ``sqrt(sys(dt)^2 + stat(T(dt))^2)`` at a wall-time budget; expressed as a fraction of
    this bound it holds for any law whose stability mode the law module states (the mapped
    and the exact Ciamarra law alike; for Hertz, whose stiffness grows with the overlap,
    the mode is taken at the peak overlap of a head-on impact at the pair's impact speed:
    :meth:`lammpsgran.laws.hertz_mindlin.HertzMindlin.stability_mode`).  The fraction stays
    well inside the bound (the stability study measures where the flow actually blows up;
    the flow dt must stay below :data:`FLOW_MARGIN` of that).  Returns ``dt``,
    ``fraction``, ``stability_bound``, ``integrator``, ``m_eff``, ``steps_per_contact``
    (contact time of the stiffest pair over dt; touching laws) and ``rule`` (one line for
    the manifest).  ``integrator``: the one the engine runs (the caller checked
    ``engine.runs(integrator)``, :mod:`lammpsgran.engines`)."""
    pair = as_pair(pair)
    scheme = integrators.integrator(integrator)
    if not 0.0 < fraction < 1.0:
        raise ValueError(f"fraction = {fraction!r}: must be in (0, 1) of the stability bound")
    bound, g, _ = scheme.law_bound(law, pair)   # 0 for a scheme no damped step keeps stable
    if bound <= 0:
        stable = [n for n, c in integrators.REGISTRY.items() if c.law_bound(law, pair)[0] > 0]
        raise NoStableStep("run.integrator", integrator,
                           f"unstable for every dt with this law's damping; use "
                           f"{' or '.join(repr(n) for n in stable)}")
    dt = fraction * bound
    at = f"m_eff = {pair.m_eff:.4g} kg" + (f", impact at {pair.speed:.3g} m/s"
                                           if law.speed_dependent else "")
    out = {"dt": dt, "fraction": fraction, "stability_bound": bound,
           "integrator": integrator, "m_eff": pair.m_eff,
           "rule": (f"{fraction:g} x the stability bound {bound:.3g} s of the stiffest pair "
                    f"({at}, {integrator})")}
    if law.touching:
        out["steps_per_contact"] = law.time_unit(pair) / dt
    return out
