"""Timestep stability: sweep ``run.dt``, classify each run, bisect the threshold, and compare
it with the bound of the integrator the engines actually run (seed report section 2.3.3).

``lammpsgran stability SCENE [--engine lammps|numpy] [--dt-min X --dt-max Y] [--cases N]
[--duration T] [--set KEY=VALUE ...] [--json] [--out DIR]``

The integrator
--------------
``--engine numpy --set run.integrator=NAME`` sweeps any of the NumPy engine's integrators
against its own bound (:mod:`lammpsgran.timestep`: ``leapfrog`` has velocity Verlet's map,
``midpoint`` the seed's ``1/w`` undamped and no stable dt with damping,
``predictor-corrector`` velocity Verlet's ``2/w`` undamped and a lower damped bound); when no
dt is stable the range is relative to the undamped bound.  Measured (numpy): ``lj-pair``
velocity Verlet, leapfrog and predictor-corrector 0.837 of 2/w, midpoint 0.811 of 1/w (the
finite amplitude's resonances, as below); ``rest`` velocity Verlet and leapfrog 0.991 of the
damped bound, predictor-corrector 0.917 of its own, midpoint unstable at every dt (0.2-3 x
1/w).  LAMMPS runs velocity Verlet only.  By default:
Both engines run velocity Verlet (LAMMPS ``fix nve`` / ``fix nve/sphere``; the NumPy engine
mirrors it step for step, :mod:`lammpsgran.engines.numpy.integrate`): ``v += h/2 a``,
``x += h v``, forces at ``x(t+h)`` *with the half-step velocity* ``v(t+h/2)`` (the dashpot
uses it), ``v += h/2 a``.  Written with ``u_n = v_{n-1/2}`` it is the staggered
(Stormer-Verlet) leapfrog of the report's eq. 4-5.  For a linear contact
``delta'' = -w^2 delta - gamma delta'`` one step is the linear map

    u_{n+1} = (1 - gamma h) u_n - w^2 h x_n
    x_{n+1} = (1 - w^2 h^2) x_n + h (1 - gamma h) u_n

with trace ``T = 2 - w^2 h^2 - gamma h`` and determinant ``D = 1 - gamma h``.  Jury's
conditions (``|D| < 1``, ``1 - T + D > 0``, ``1 + T + D > 0``) reduce to
``w^2 h^2 + 2 gamma h < 4``, i.e.

    h < h_max = (sqrt(gamma^2 + 4 w^2) - gamma) / w^2          (:func:`verlet_bound`)

which is ``2 / w`` without damping (the characteristic equation ``z^2 - (2 - w^2 h^2) z + 1
= 0`` has ``|z| = 1`` iff ``w h <= 2``; at ``w h = 2`` the root ``z = -1`` is double, so the
bound is strict) and tends to ``2 / gamma`` when the dashpot dominates.  Damping *lowers* the
bound: the half-step velocity lags the true one.

Lennard-Jones (``lj-pair``): one disk of mass ``m`` beside a pinned partner, small oscillation
about ``r_min = 2^(1/6) sigma``.  ``w^2 = U''(r_min) / m`` with
``U''(r) = (24 eps / r^2) (26 (s/r)^12 - 7 (s/r)^6)`` (:func:`lammpsgran.laws.lennard_jones.lj_stiffness`);
at ``r_min`` the bracket is ``26/4 - 7/2 = 3``, so ``U''(r_min) = 72 eps / r_min^2
= 72 eps / (2^(1/3) sigma^2) = 57.146 eps / sigma^2`` and ``w^2 = 57.146 eps / (sigma^2 m)``
(one factor ``2^(1/3)`` only).  For the built-in scene (eps = 1e-4 J, sigma = 8 mm,
m = 0.181 g): ``w = 702.5 rad/s``, period 8.94 ms, ``h_max = 2/w = 2.847 ms``.
Two free disks: ``m -> m_eff = m/2``.

Hooke family: ``w^2 = kn / m_eff``, ``gamma = gamma_n`` (LAMMPS's damping force is
``m_eff gamma_n v_n``), ``m_eff`` the scene's stiffest contact
(:func:`lammpsgran.plan.smallest_m_eff`: a frozen wall disk is infinitely massive, so a lone
disk on the floor has ``m_eff = m``).  ``ciamarra`` runs exactly in both engines (LAMMPS: the
``gran/ciamarra`` plugin); its unloading is undamped, so its bound is the undamped ``2/w``
(conservative).  Tangential modes are slower
(frozen partner, disk inertia ``m r^2/2``: ``w_t^2 = 3 kt / m = (6/7) kn/m``); the viscous
tangential dashpot alone needs ``3 gamma_t h < 2`` but is capped by Coulomb's ``mu |F_n|``, so
it chatters instead of diverging (reported as ``tangential_dt``, not used for the bound).
The bound is for one contact: a disk held by ``z`` contacts is stiffer (up to ~``sqrt(z)``
times ``w``).

Where the seed report differs (section 2.3.3)
---------------------------------------------
1. It analyses the *three-level* leapfrog for a first-order equation, ``U_{n+1} - U_{n-1}
   = 2 dt f(U_n)`` applied to ``y' = lambda y`` (characteristic ``z^2 - 2 dt lambda z - 1 =
   0``), stable iff ``lambda`` is imaginary and ``|dt lambda| < 1``; with ``lambda = i w``
   it concludes ``dt < 1/w``.  The engines (and the report's own eq. 4-5) run the staggered
   scheme, stable for ``dt < 2/w``: the report's bound is a factor 2 too strict.  With any
   damping its scheme has ``Re lambda < 0`` and, since ``z1 z2 = -1``, is unstable for *every*
   dt; for the Hooke family we quote its undamped value ``1/w`` (:func:`seed_bound`).
2. Its linearisation writes ``x'' = C Phi(x)``, ``C = 48 eps sigma^6 / m``, with
   ``Phi = sigma^6/x^6 - 1/(2 x^7)``; from its own force law the correct one is
   ``Phi = sigma^6/x^13 - 1/(2 x^7)`` (its ``Phi'(d) = -13 sigma^6/d^14 + 7/(2 d^8)`` is the
   derivative of the correct ``Phi``; its ``Phi(d)`` also has ``1/(2 d^8)`` for
   ``1/(2 d^7)``).  The constant of the expansion, ``Phi(d) - d Phi'(d)``, is
   ``14 sigma^6/d^13 - 4/d^7``, not ``14 sigma^6/d^14 - 4/d^7``.  None of this touches the
   bound: ``C |Phi'(d)| = U''(d)/m`` exactly (checked in the tests), so its bound is
   ``1/w`` with our ``w`` (:func:`seed_lj_bound` evaluates its final formula as printed).
3. Its ``sigma/d > (7/26)^(1/6)`` (``d`` inside the inflection point) for ``w^2 > 0`` is right.

Classifying a run
-----------------
Each run is classified by :func:`lammpsgran.analysis.stability.classify` (that module's
docstring says how): *unstable* (the run stopped, non-finite energy, an escaped disk, or an
energy error above ``ENERGY_GROWTH = 2`` energy scales), *inaccurate* (energy error above
``run.accuracy``), else *stable*.  Frames are dumped every step (or often enough for ~2000).

The sweep runs ``--cases`` dts spaced geometrically over ``[--dt-min, --dt-max]`` (default
``0.2 .. 3`` times the bound), then bisects (geometric midpoints) between the largest dt
below which every case is not unstable and the first unstable one, until they are within
``BISECT_RTOL = 2%``; ``measured_dt_max`` is the largest dt found not unstable.  Cases not
unstable above it are listed as ``windows``: finite-amplitude orbits are not monotone in dt
(see below).

What the measurements show (both engines agree case for case).  ``rest`` (a lasting Hooke
contact): unstable between 0.991 and 1.006 of the damped bound 0.513 ms, i.e. well below the
undamped 2/w = 0.595 ms -- the damping term is real.  ``lj-pair``: the linear bound holds for
the small oscillation (cases up to 1.005 x bound stay bounded), but the 0.9% release
amplitude excites the map's *nonlinear resonances* at rotation angles ``2 pi p/q`` per step,
``w h = 2 sin(pi p/q)``: period 4 at ``w h = sqrt 2`` and, strongest because the LJ well is
asymmetric (cubic term), period 3 at ``w h = sqrt 3`` (unstable from ``w h = 1.69``), where
the disk is pumped out of the well and lost.  So the *first* instability is at 0.845 of the
bound, with stable windows above it; at 0.11% amplitude it moves to 0.988.  Either way it is
far above the report's ``1/w`` (0.5 of the bound).  Single collisions (``bounce``,
``two-disk``) are transients of ``t_c / h`` ~ 2 steps: nothing grows for long, but the
discrete restitution depends on the phase at which the contact starts and exceeds 1 for some
phases, so repeated impacts gain energy below the bound (``bounce``, 0.86) while one
free-free impact survives above it (``two-disk``, 1.35).  Energy errors of stable runs near
the bound reach 1.2 ``E_s`` (below ``ENERGY_GROWTH``).

Failure demonstrations (seed 2.1, 2.3.2, 2.4): :func:`lj_head_on` (two free LJ disks head-on:
at a large ``v dt`` they jump past each other -- the x-order swaps -- or land deep inside
each other); the diagnostics :func:`~lammpsgran.analysis.stability.peak_forces` (peak
contact force per frame: it grows by orders of magnitude with dt after deep overlap, then
NaN / lost atoms) and :func:`~lammpsgran.analysis.stability.escapes` (free disks beyond the
walls per frame, for either engine; ``walls.spacing = gap`` lets them out), re-exported
here.
"""

from __future__ import annotations

import json
import math
import tempfile
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from lammpsgran.integrators import DEFAULT as DEFAULT_INTEGRATOR
from lammpsgran.timestep import verlet_bound  # noqa: F401  (the one copy of the bound)
from lammpsgran.rundir.format import iter_frames
from lammpsgran.scene.model import Scene, SceneError, load_scene
from lammpsgran.analysis.errors import NotComputedError
# the diagnostics of one run, at home in analysis/
from lammpsgran.analysis.stability import ENERGY_GROWTH, classify, peak_forces

BISECT_RTOL = 0.02      # bisection stops when (hi - lo) / lo < this
DEFAULT_RANGE = (0.2, 3.0)   # default dt range, in units of the bound
DEFAULT_CASES = 12
MAX_FRAMES = 2000       # dump often enough to see the energy oscillate, not more


# ----------------------------------------------------------------------------- bounds
from lammpsgran.integrators.verlet import verlet_amplification  # noqa: E402,F401  (its home)
from lammpsgran.engines import DEFAULT_ENGINE  # noqa: E402


def seed_bound(w: float) -> float:
    """The report's bound ``dt < 1/|lambda|`` with ``lambda = i w`` (three-level leapfrog)."""
    return 1.0 / w


def seed_phi(x, sigma: float):
    """``Phi(x)`` as printed in the report: ``sigma^6/x^6 - 1/(2 x^7)`` (wrong exponent)."""
    return sigma**6 / x**6 - 1.0 / (2.0 * x**7)


def correct_phi(x, sigma: float):
    """``Phi(x) = sigma^6/x^13 - 1/(2 x^7)``: ``x'' = C Phi(x)`` for the report's force law."""
    return sigma**6 / x**13 - 1.0 / (2.0 * x**7)


def seed_phi_prime(d, sigma: float):
    """The report's ``Phi'(d) = -13 sigma^6/d^14 + 7/(2 d^8)`` (that of :func:`correct_phi`)."""
    return -13.0 * sigma**6 / d**14 + 7.0 / (2.0 * d**8)


def seed_lj_bound(epsilon: float, sigma: float, m: float, d: float) -> float:
    """The report's final formula, as printed:
    ``dt < 1 / |sqrt((48 eps sigma^6 / m) (-13 sigma^6/d^14 + 7/(2 d^8)))|`` [s]."""
    c = 48.0 * epsilon * sigma**6 / m
    return 1.0 / abs(math.sqrt(abs(c * seed_phi_prime(d, sigma))))


@dataclass
class Bound:
    """The linear stability bound of one scene, SI units.  ``dt`` is 0 when no dt is stable
    (the midpoint rule with damping); ``unit_dt`` is what the sweep's range is relative to
    (``dt``, or then the undamped bound)."""

    dt: float                # our bound [s]
    seed_dt: float           # the report's [s]
    w: float                 # [rad/s]
    gamma: float             # damping rate in the bound [1/s]
    m_eff: float             # [kg]
    formula: str
    tangential_dt: float | None = None
    integrator: str = DEFAULT_INTEGRATOR
    unit_dt: float = 0.0

    def __post_init__(self):
        self.unit_dt = self.unit_dt or self.dt

    def to_dict(self) -> dict:
        """Every field by name (SI units), as the sweep's record holds the bound
        (:meth:`StabilitySweep.to_dict`)."""
        return asdict(self)


def bound_for(plan, engine: str = DEFAULT_ENGINE) -> Bound:
    """The bound for a :class:`lammpsgran.plan.Plan` run by ``engine`` with the plan's
    integrator (``run.integrator``, which the engine runs: checked here), module docstring
    and the integrator's file (:mod:`lammpsgran.integrators`).  The law and pair that bind
    are the plan's stiffest (:func:`lammpsgran.plan.stiffest`)."""
    from lammpsgran import integrators
    from lammpsgran.engines import check_integrator
    from lammpsgran.plan import stiffest
    integ = check_integrator(engine, plan.notes.get("integrator", DEFAULT_INTEGRATOR))
    scheme = integrators.integrator(integ)
    speed = (plan.notes.get("stiffest_pair") or {}).get("impact_speed", 0.0)
    law, pair, _ = stiffest(plan.system, plan.law, plan.wall_law, speed)
    m = pair.m_eff
    if not law.touching:
        d = law.r_min
        w = law.frequency(m)
        return Bound(dt=scheme.bound(w), seed_dt=seed_lj_bound(law.epsilon,
                     law.sigma, m, d), w=w, gamma=0.0, m_eff=m, integrator=integ,
                     formula=f"{scheme.formula}, w^2 = U''(r_min)/m_eff = 72 eps/(r_min^2 "
                             "m_eff); seed: 1/w")
    # the law's mode (ciamarra: the exact law in both engines, whose damped loading binds;
    # hertz-mindlin: linearised at the peak overlap of the scene's impact speed)
    w, _ = law.stability_mode(pair)
    tang = None
    if law.rotates and getattr(law, "gamma_t", 0.0) > 0:
        tang = 2.0 / (3.0 * law.gamma_t)
    # the integrator's bound for this law (the midpoint rule: none with any damping)
    dt, gamma, unit = scheme.law_bound(law, pair)
    stiff = "kn/m_eff" if not law.speed_dependent else \
        "dF/d delta / m_eff at the impact's peak overlap"
    return Bound(dt=dt, seed_dt=seed_bound(w), w=w, gamma=gamma, m_eff=m, integrator=integ,
                 formula=f"{scheme.formula}, w^2 = {stiff}; seed: 1/w (undamped; its "
                         "scheme is unstable for any dt with damping)",
                 tangential_dt=tang, unit_dt=unit)


# --------------------------------------------------------------------------- per run
@dataclass
class Case:
    """One run of the sweep.  ``dt`` [s]; ``energy_error`` in units of ``E_s``."""

    dt: float
    cls: str
    reason: str
    energy_error: float | None
    status: str
    steps: int
    steps_done: int | None
    dt_over_bound: float = 0.0
    bisection: bool = False
    peak_force: float | None = None
    escaped: int = 0

    def to_dict(self) -> dict:
        """Every field by name, ``cls`` as ``"class"`` (``"stable"``, ``"inaccurate"`` or
        ``"unstable"``)."""
        d = asdict(self)
        d["class"] = d.pop("cls")
        return d


def run_case(scene: Scene, dt: float, out, *, engine: str = DEFAULT_ENGINE,
             duration: float | None = None) -> tuple[Case, object]:
    """Run ``scene`` with ``run.dt = dt`` into ``out`` and classify it.  Returns
    ``(Case, plan)``."""
    from lammpsgran.engines.orchestrator import prepare, run_plan
    over = [f"run.dt={dt!r}"]
    if duration is not None:
        over.append(f"run.duration={duration!r}")
    sc = load_scene(scene, over)
    steps = sc.run.steps or max(1, round(sc.run.duration / dt))
    sc = load_scene(sc, [f"run.dump_every={max(1, steps // MAX_FRAMES)}"])
    plan, out = prepare(sc, out, engine=engine)
    manifest = run_plan(plan, out, engine=engine, progress=False)
    cls, reason, err, extras = classify(out, plan, manifest, sc.run.accuracy)
    return Case(dt=float(dt), cls=cls, reason=reason, energy_error=err,
                status=manifest.status, steps=plan.steps,
                steps_done=manifest.steps_done, **extras), plan


# ---------------------------------------------------------------------------- sweep
class StabilitySweep:
    """Sweep the timestep of a scene: ``StabilitySweep().compute(scene, ...)`` runs the cases
    and returns ``self`` (not an analysis of one run: it makes runs).

    Results: :attr:`bound` (:class:`Bound`), :attr:`cases` (list of :class:`Case`, sorted by
    dt), :attr:`measured_dt_max` [s] (None when no case or every case was unstable),
    :attr:`accurate_dt_max` [s], :attr:`windows` (dts above the threshold that were not
    unstable), :meth:`to_dict`, :meth:`table`.
    """

    def __init__(self, rtol: float = BISECT_RTOL):
        self.rtol = rtol
        self._computed = False

    def _require(self) -> None:
        if not self._computed:
            raise NotComputedError("StabilitySweep: call .compute(scene) before reading its "
                                   "results")

    def compute(self, scene, engine: str = DEFAULT_ENGINE, dt_min: float | None = None,
                dt_max: float | None = None, n: int = DEFAULT_CASES,
                duration: float | None = None, overrides=None, out=None,
                bisect: bool = True) -> "StabilitySweep":
        """Run the sweep on ``engine`` and return ``self``.

        ``scene``: a scene (name, path, table or :class:`~lammpsgran.scene.model.Scene`),
        with ``overrides`` (``KEY=VALUE`` strings, as ``--set``) and ``duration`` [s] (None:
        the scene's) applied.  ``n`` cases at dts spaced geometrically over ``[dt_min,
        dt_max]`` [s] (default 0.2 .. 3 times the bound's ``unit_dt``, :data:`DEFAULT_RANGE`),
        then, with ``bisect``, geometric bisection to ``rtol`` of the first instability (and
        of the last, when cases above it are not unstable; module docstring).  Each case is a
        run directory ``case-NNN`` in ``out`` (None: a temporary directory, deleted at the
        end).  Raises :class:`~lammpsgran.errors.SceneError` for a bad scene or override, and
        for a bad range or case count (:func:`check_range`)."""
        from lammpsgran.plan import make_plan
        base = load_scene(scene, list(overrides or []))
        if duration is not None:
            base = load_scene(base, [f"run.duration={duration!r}"])
        self.scene, self.engine = base, engine
        # any explicit dt: the bound needs the system and the law, not dt = "auto"'s search
        self._bound = bound_for(make_plan(load_scene(base, ["run.dt=1.0"])), engine)
        unit = self._bound.unit_dt
        lo = dt_min if dt_min is not None else DEFAULT_RANGE[0] * unit
        hi = dt_max if dt_max is not None else DEFAULT_RANGE[1] * unit
        check_range(lo, hi, n)
        self.dt_range = (lo, hi)
        grid = np.geomspace(lo, hi, n) if n > 1 else np.array([lo])
        tmp = None
        if out is None:
            tmp = tempfile.TemporaryDirectory(prefix="lammpsgran-stability-")
            root = Path(tmp.name)
        else:
            root = Path(out)
        self._cases: list[Case] = []
        try:
            def run(dt, bis=False):
                case, _ = run_case(base, float(dt), root / f"case-{len(self._cases):03d}",
                                   engine=engine)
                case.bisection = bis
                case.dt_over_bound = case.dt / self._bound.unit_dt
                self._cases.append(case)
                return case

            for dt in grid:
                run(dt)
            self._measured = self._last = None
            first = next((k for k, c in enumerate(self._cases) if c.cls == "unstable"), None)
            if first is None:
                self._note = f"no case unstable up to dt = {hi:.4g} s"
            elif first == 0:
                self._note = f"already unstable at dt_min = {lo:.4g} s"
            else:
                self._measured, b = self._bisect(run, self._cases[first - 1].dt,
                                                 self._cases[first].dt, bisect)
                self._note = (f"bisected to {100 * self.rtol:g}%: stable up to "
                              f"{self._measured:.4g} s, unstable at {b:.4g} s")
                # Finite-amplitude orbits are not monotone in dt: past the first instability
                # a case may be stable again.  The last threshold is the linear one.
                grid_cases = self._cases[:len(grid)]
                last = max(k for k, c in enumerate(grid_cases) if c.cls != "unstable")
                if last + 1 < len(grid_cases) and last > first:
                    self._last, _ = self._bisect(run, grid_cases[last].dt,
                                                 grid_cases[last + 1].dt, bisect)
                else:
                    self._last = self._measured
        finally:
            if tmp is not None:
                tmp.cleanup()
        self._cases.sort(key=lambda c: c.dt)
        self._computed = True
        return self

    def _bisect(self, run, a: float, b: float, enabled: bool) -> tuple[float, float]:
        """Geometric bisection between a not-unstable ``a`` and an unstable ``b``."""
        while enabled and (b - a) / a > self.rtol:
            mid = math.sqrt(a * b)
            if run(mid, True).cls == "unstable":
                b = mid
            else:
                a = mid
        return a, b

    # ---------------------------------------------------------------- results
    @property
    def bound(self) -> Bound:
        """The linear stability bound of the scene on its engine and integrator
        (:func:`bound_for`)."""
        self._require()
        return self._bound

    @property
    def cases(self) -> list[Case]:
        """Every case run, the bisection's included (``bisection``), sorted by dt."""
        self._require()
        return list(self._cases)

    @property
    def measured_dt_max(self) -> float | None:
        """Largest dt [s] not unstable, below which every case was not unstable."""
        self._require()
        return self._measured

    @property
    def measured_dt_last(self) -> float | None:
        """Largest dt [s] not unstable anywhere in the sweep, bisected against the next case:
        above it every case is unstable.  Equals :attr:`measured_dt_max` unless there are
        :attr:`windows`."""
        self._require()
        return self._last

    @property
    def accurate_dt_max(self) -> float | None:
        """Largest dt [s] of the cases below which every case was ``stable`` (not bisected)."""
        self._require()
        best = None
        for c in self._cases:
            if c.cls != "stable":
                break
            best = c.dt
        return best

    @property
    def windows(self) -> list[float]:
        """dts [s] above the measured threshold that were *not* unstable."""
        self._require()
        if self._measured is None:
            return []
        return [c.dt for c in self._cases if c.dt > self._measured and c.cls != "unstable"]

    def to_dict(self) -> dict:
        """The sweep as JSON-ready records (``lammpsgran stability --json``): the scene,
        engine, model and integrator, the measured thresholds [s] and their ratio to the
        bound, the accurate dt, the windows, the range, the bound (:meth:`Bound.to_dict`),
        the thresholds of the classes and every case (:meth:`Case.to_dict`)."""
        self._require()
        b = self._bound
        m = self._measured
        return {
            "scene": self.scene.name, "engine": self.engine, "model": self.scene.contact.model,
            "measured_dt_max": m, "bound_dt": b.dt, "seed_bound_dt": b.seed_dt,
            "measured_over_bound": m / b.dt if m and b.dt else None,
            "integrator": b.integrator,
            "measured_dt_last": self._last,
            "accurate_dt_max": self.accurate_dt_max, "windows": self.windows,
            "dt_range": list(self.dt_range), "note": self._note,
            "bound": b.to_dict(),
            "thresholds": {"energy_growth": ENERGY_GROWTH, "accuracy": self.scene.run.accuracy,
                           "bisect_rtol": self.rtol},
            "cases": [c.to_dict() for c in self._cases],
        }

    def table(self) -> str:
        """The sweep as text for a terminal: the bound and the seed report's, the classes,
        one line per case (bisection cases starred), the measured threshold against both
        bounds and the resonance windows."""
        self._require()
        b, acc = self._bound, self.scene.run.accuracy
        lines = [
            f"stability of {self.scene.name!r} ({self.scene.contact.model}, engine {self.engine}, "
            f"integrator {b.integrator})",
            f"  bound ({b.integrator}): {b.dt:.4g} s   [{b.formula}]"
            + ("" if b.dt else f"\n  (no stable dt; dt/bound below is relative to the undamped "
                               f"{b.unit_dt:.4g} s)"),
            f"    w = {b.w:.5g} rad/s, gamma = {b.gamma:.5g} 1/s, m_eff = {b.m_eff:.4g} kg",
            f"  seed report's bound (three-level leapfrog): {b.seed_dt:.4g} s "
            f"= {b.seed_dt / b.unit_dt:.3g} x ours",
            f"  classes: unstable = run stopped / NaN / escaped disk / energy error > "
            f"{ENERGY_GROWTH:g}; inaccurate = energy error > {acc:g}",
            "",
            f"  {'dt [s]':>11} {'dt/bound':>9} {'class':>10} {'energy err':>11}  reason",
        ]
        for c in self._cases:
            err = "-" if c.energy_error is None else f"{c.energy_error:.3g}"
            mark = "*" if c.bisection else " "
            lines.append(f" {mark}{c.dt:11.4g} {c.dt_over_bound:9.3f} {c.cls:>10} {err:>11}  "
                         f"{c.reason[:70]}")
        m = self._measured
        lines += ["", "  (* bisection)",
                  f"  measured dt_max = {m:.4g} s = {m / b.unit_dt:.3f} x bound, "
                  f"{m / b.seed_dt:.3f} x seed's" if m else f"  measured dt_max: none "
                  f"({self._note})",
                  f"  {self._note}"]
        if self.windows:
            lines.append("  not unstable above it (resonance windows): "
                         + ", ".join(f"{d:.4g}" for d in self.windows))
            lines.append(f"  every case unstable above {self._last:.4g} s = "
                         f"{self._last / b.unit_dt:.3f} x bound")
        return "\n".join(lines)


def check_range(dt_min: float, dt_max: float, n: int) -> None:
    """Raise :class:`SceneError` naming the flag, the value and what is allowed."""
    for flag, v in (("--dt-min", dt_min), ("--dt-max", dt_max)):
        if not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
            raise SceneError(flag, v, "must be a timestep > 0 (seconds)")
    if dt_min >= dt_max:
        raise SceneError("--dt-min", dt_min, f"must be < --dt-max = {dt_max!r}")
    if not isinstance(n, int) or n < 2:
        raise SceneError("--cases", n, "must be a whole number >= 2")


# ----------------------------------------------------------------- failure demos
def lj_head_on(speed: float, dt: float, out, *, engine: str = DEFAULT_ENGINE,
               epsilon: float = 1e-4, diameter: float = 0.008, gap: float = 2.4) -> dict:
    """Two free Lennard-Jones disks head-on at ``+-speed`` [m/s] with step ``dt`` [s],
    starting ``gap`` sigmas apart (inside the 2.5 sigma cutoff, so no step skips its edge).

    Returns ``{"status", "swapped": the x-order of the two disks reversed (they passed
    through each other), "min_separation": smallest centre distance / sigma over the dumped
    frames, "peak_force" [N], "frames"}``.  Exact dynamics never lets them closer than
    ``r*`` with ``4 eps (sigma/r*)^12 ~ m_eff v_rel^2 / 2``.
    """
    from lammpsgran.engines.orchestrator import prepare, run_plan
    width = 0.4
    gap = gap * diameter
    steps = max(4, int(math.ceil(2.0 * gap / (speed * dt))))
    scene = {
        "name": "lj-head-on", "domain": {"shape": "open", "width": width, "height": 0.1},
        "particles": {"diameters": [diameter], "list": [
            {"x": 0.5 * width - 0.5 * gap, "y": 0.05, "vx": speed},
            {"x": 0.5 * width + 0.5 * gap, "y": 0.05, "vx": -speed}]},
        "contact": {"model": "lennard-jones", "epsilon": epsilon, "sigma": diameter,
                    "cutoff": 2.5 * diameter},
        "run": {"dt": dt, "steps": steps, "dump_every": 1},
    }
    plan, out = prepare(scene, out, engine=engine)
    manifest = run_plan(plan, out, engine=engine, progress=False)
    xs = [f.x[:, 0] for f in iter_frames(out) if len(f.x) == 2]
    sep = np.array([x[1] - x[0] for x in xs])
    finite = sep[np.isfinite(sep)]
    return {"status": manifest.status, "message": manifest.message,
            "swapped": bool(np.any(finite < 0)),
            "min_separation": float(np.min(np.abs(finite)) / diameter) if len(finite) else None,
            "peak_force": peak_forces(out)["overall"], "frames": len(xs), "steps": steps}
