"""A validated scene resolved into what an engine runs: the System, the law, dt and steps.

Both engines take a :class:`Plan`, so they start from the same arrays with the same numbers;
the LAMMPS deck and the NumPy engine differ only in how they apply the physics.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from lammpsgran.laws import ContactLaw, law_class, make_law
from lammpsgran.setup.packing import build_system
from lammpsgran.scene.model import Scene, SceneError
from lammpsgran.setup.system import FREE, WHEEL, System

AUTO_DT_FRACTION = 50      # dt = t_c / 50 for the Hooke family when run.dt = "auto"
ENERGY_LIMIT_FACTOR = 1e3  # a run whose KE exceeds this times its energy scale has blown up

# ------------------------------------------------------------------ derived-quantity limits
# The scene loader checks each key alone; these catch combinations whose derived quantities
# overflow or exhaust the machine, where they are derived, naming the key to change.
MAX_STEPS = 2**31 - 1          # one LAMMPS `run N` takes a 32-bit int
MAX_DISKS = 5_000_000          # free disks (packing 1e7 disks hung for minutes at 1 GB)
MAX_WALL_DISKS = 5_000_000     # ghost disks of the walls
MIN_ACCURACY = 1e-4            # run.accuracy for dt = "auto": below it the search integrates
                               # ~1e5+ steps per trial collision: 3 s (1e-4), 35 s (1e-5), 140 s
                               # (1e-6) for lj-gas, measured
MAX_AUTO_DAMPING = 10.0        # dt = "auto" times a collision; beyond 10x critical damping
                               # (gamma_n / 2 w0) the disks stick, the search walks down to
                               # its floor (5 s at 19x, 35 s at 600x on two-disk, measured)
TINY = 1e-290                  # a positive mass, time or energy below this divides to inf
MAX_LAMMPS_MU = 1e4            # PairGranHookeHistory::settings refuses xmu > 10000

# typical magnitudes: when a derived quantity overflows, the key furthest from its typical
# value (in decades) is the one named
_TYPICAL = {"particles.density": 1e3, "particles.thickness": 3e-3, "particles.diameters": 1e-2,
            "particles.speed": 1.0, "particles.count": 100.0, "walls.diameter": 1e-2,
            "walls.inner_omega": 1.0, "domain.width": 0.1, "domain.height": 0.1,
            "domain.inner_radius": 0.05, "domain.outer_radius": 0.1, "contact.kn": 3e3,
            "contact.kt": 1e3, "contact.gamma_n": 1e3, "contact.gamma_t": 1e3,
            "contact.mu": 0.3, "contact.epsilon": 1e-4, "contact.sigma": 1e-2,
            "contact.cutoff": 2e-2, "run.dt": 1e-5, "run.duration": 1.0, "run.steps": 1e4,
            "run.gravity": 10.0, "run.accuracy": 1e-2}


def _value(scene: Scene, key: str):
    section, name = key.split(".")
    v = getattr(getattr(scene, section), name)
    if isinstance(v, (list, tuple)):
        nums = [abs(float(x)) for x in v if isinstance(x, (int, float))]
        v = max(nums, key=lambda x: abs(math.log10(x)) if x > 0 else 0.0) if nums else 0.0
    return v


def blame(scene: Scene, keys) -> str:
    """Of ``keys``, the one whose value is the most decades from its typical magnitude."""
    def decades(key):
        try:
            v = abs(float(_value(scene, key)))
        except (TypeError, ValueError, AttributeError):
            return -1.0
        if v == 0 or not math.isfinite(v):
            return 400.0 if v else -1.0
        return abs(math.log10(v / _TYPICAL.get(key, 1.0)))
    scores = [decades(k) for k in keys]
    top = max(scores)
    # ties (a derived default such as kt = 2/7 kn) go to the key listed first
    return next(k for k, d in zip(keys, scores) if d >= top - 1.0)


def _fail(scene: Scene, keys, what: str):
    key = blame(scene, keys)
    return SceneError(key, _value(scene, key), what)


_MASS_KEYS = ("particles.density", "particles.thickness", "particles.diameters",
              "walls.diameter")
_SIZE_KEYS = ("domain.width", "domain.height", "domain.inner_radius", "domain.outer_radius",
              "particles.diameters", "particles.count", "walls.diameter")
_LAW_KEYS = ("contact.kn", "contact.kt", "contact.gamma_n", "contact.gamma_t", "contact.mu",
             "contact.epsilon", "contact.sigma", "contact.cutoff", "particles.density",
             "particles.thickness", "particles.diameters", "particles.speed", "run.accuracy")
_ARITHMETIC = (OverflowError, ZeroDivisionError, FloatingPointError)


def _is_arithmetic(exc: Exception) -> bool:
    # float('nan') -> int and friends raise ValueError with these words
    return isinstance(exc, _ARITHMETIC) or (
        isinstance(exc, ValueError) and not isinstance(exc, SceneError)
        and any(w in str(exc) for w in ("NaN", "nan", "infinity", "inf", "math domain")))


def check_derived(scene: Scene) -> None:
    """Masses, disk counts and wall counts a scene implies, before anything is built."""
    p, dom, w = scene.particles, scene.domain, scene.walls
    diameters = [q.diameter for q in p.list] if p.list else list(p.diameters)
    if w.kind == "ghost":
        diameters.append(scene.wall_diameter)
    with np.errstate(all="ignore"):
        for d in diameters:
            try:
                m = p.density * math.pi * (0.5 * d) * (0.5 * d) * p.thickness
            except OverflowError:
                m = math.inf
            if not (TINY < m < math.inf):
                raise _fail(scene, _MASS_KEYS, f"a disk of diameter {d:g} m then has mass "
                            f"{m:g} kg (density * pi r^2 * thickness), which no arithmetic "
                            "survives; give physical sizes and densities")
        area = dom.area
        if not (TINY < area < math.inf):
            raise _fail(scene, _SIZE_KEYS[:4], f"the domain's area is {area:g} m^2")
        if not p.list and p.packing_fraction:
            mean_area = sum(f * math.pi * (0.5 * d) ** 2 for d, f in zip(p.diameters, p.fractions))
            n = p.packing_fraction * area / mean_area
            if not n <= MAX_DISKS:
                raise _fail(scene, ("domain.width", "domain.height", "domain.inner_radius",
                                    "domain.outer_radius", "particles.diameters"),
                            f"particles.packing_fraction = {p.packing_fraction:g} in this domain "
                            f"means {n:.3g} disks; at most {MAX_DISKS} (a smaller domain or "
                            "larger disks)")
        if not p.list and p.count > MAX_DISKS:
            raise SceneError("particles.count", p.count, f"must be at most {MAX_DISKS}")
        if w.kind == "ghost":
            perimeter = (2 * (dom.width + dom.height) if dom.shape == "box" else
                         2 * math.pi * (dom.inner_radius + dom.outer_radius))
            n_wall = perimeter / (w.spacing_ratio * scene.wall_diameter)
            if not n_wall <= MAX_WALL_DISKS:
                raise _fail(scene, ("domain.width", "domain.height", "domain.inner_radius",
                                    "domain.outer_radius", "walls.diameter"),
                            f"the walls then need {n_wall:.3g} ghost disks; at most "
                            f"{MAX_WALL_DISKS} (a smaller domain or larger walls.diameter)")
    if scene.run.dt == "auto" and scene.run.accuracy < MIN_ACCURACY:
        raise SceneError("run.accuracy", scene.run.accuracy,
                         f"must be >= {MIN_ACCURACY:g} for dt = \"auto\" (the search would "
                         "take minutes); give run.dt in seconds for a tighter run")


@dataclass
class Plan:
    scene: Scene
    system: System
    law: ContactLaw
    dt: float
    steps: int
    dump_every: int
    gravity: tuple[float, float]
    energy_limit: float
    notes: dict = field(default_factory=dict)

    @property
    def duration(self) -> float:
        return self.dt * self.steps


def smallest_m_eff(system: System) -> float:
    """The lightest pair a contact can form: two of the lightest free disks, or the lightest
    free disk against a wheel disk.  Frozen walls give m_eff = m, never the smallest."""
    m_free = system.mass[system.role == FREE]
    if len(m_free) == 0:
        return float(system.mass.min())
    m = float(m_free.min())
    cands = [m / 2 if len(m_free) > 1 else m]
    if np.any(system.role == WHEEL):
        mw = float(system.mass[system.role == WHEEL].min())
        cands.append(m * mw / (m + mw))
    return min(cands)


def reference_m_eff(system: System) -> float:
    """The typical free-free pair (mean free mass / 2), used for the ciamarra mapping."""
    m_free = system.mass[system.role == FREE]
    return float(m_free.mean()) / 2 if len(m_free) else float(system.mass.mean()) / 2


def law_for(scene: Scene, system: System) -> tuple[ContactLaw, dict]:
    """The scene's contact law with everything that depends on the system fixed (material
    constants, the ciamarra mapping for the typical pair); notes for the manifest."""
    c = scene.contact
    notes: dict = {}
    names = law_class(c.model).parameters
    params = {k: getattr(c, k) for k in ("kn", "kt", "gamma_n", "gamma_t", "mu", "epsilon",
                                         "sigma", "cutoff") if k in names}
    if "material" in names and c.material:
        from lammpsgran.elastic.forcelaw import hooke_from_material
        r = 0.5 * scene.mean_diameter
        mat = hooke_from_material(c.material["youngs_modulus"], c.material["poisson_ratio"],
                                  c.material["restitution"], r, scene.particles.thickness,
                                  scene.particles.density, model=c.model)
        params.update(kn=mat["kn"], kt=mat["kt"], gamma_n=mat["gamma_n"])
        notes["material"] = {k: v for k, v in mat.items() if k != "derivation"}
        notes["material_derivation"] = mat.get("derivation", "")
    law = make_law(c.model, **params)
    notes.update(law.prepare(reference_m_eff(system)))
    return law, notes


def conservative_dt(law: ContactLaw, system: System) -> tuple[float, str]:
    """The fixed rule of thumb ``t_c / 50`` (Lennard-Jones: ``T / 50`` of the small oscillation
    about the potential minimum) -- what ``dt = "auto"`` is measured against.  A law LAMMPS
    runs as a mapping (ciamarra) honours the shorter of the two contacts."""
    m = smallest_m_eff(system)
    unit = min(law.time_unit(m), law.as_run_by("lammps").time_unit(m))
    what = "t_c" if law.is_granular else "T"
    how = (f"t_c = {unit:.4g} s at m_eff = {m:.4g} kg" if law.is_granular else
           f"T = 2 pi sqrt(m_eff/U''(r_min)) = {unit:.4g} s")
    return unit / AUTO_DT_FRACTION, f"{what}/{AUTO_DT_FRACTION}, {how}"


def overdamping(law: ContactLaw, system: System, engine: str = "lammps") -> float:
    """The damping ratio ``gamma_n / (2 sqrt(kn / m_eff))`` of the stiffest pair, for the
    forms of the law that damp in both phases (0 for Lennard-Jones)."""
    if not law.is_granular:
        return 0.0
    m = smallest_m_eff(system)
    forms = [f for f in (law, law.as_run_by(engine)) if not getattr(f, "loading_only", False)]
    return max((f.gamma_n / (2.0 * math.sqrt(f.kn / m)) for f in forms), default=0.0)


def auto_dt(law: ContactLaw, system: System, accuracy: float = 0.01,
            engine: str = "lammps") -> tuple[float, str, dict]:
    """``run.dt = "auto"``: the largest dt meeting ``accuracy`` (:mod:`lammpsgran.timestep`)."""
    from lammpsgran.timestep import accurate_dt
    free = system.role == FREE
    v_typ = float(np.sqrt(np.mean(np.sum(system.v[free] ** 2, axis=1)))) if free.any() else 0.0
    res = accurate_dt(law, smallest_m_eff(system), accuracy, v_typ, engine=engine)
    return res["dt"], f"auto: {res['rule']}", res


def energy_scale(system: System, law: ContactLaw, gravity) -> float:
    """An energy [J] no healthy run exceeds by orders of magnitude (for the blow-up guard)."""
    free = system.role == FREE
    M = float(system.mass[free].sum())
    ke0 = 0.5 * float(np.sum(system.mass[free, None] * system.v[free] ** 2))
    xlo, xhi, ylo, yhi = system.box
    span = max(xhi - xlo, yhi - ylo)
    g = math.hypot(*gravity)
    wheel = system.role == WHEEL
    v_wheel = float(np.max(np.hypot(*system.v[wheel].T))) if wheel.any() else 0.0
    lj = free.sum() * law.epsilon
    return max(ke0, M * g * span, 0.5 * M * v_wheel**2, lj, 0.5 * M * 0.01**2, 1e-30)


def make_plan(scene: Scene, engine: str = "lammps") -> Plan:
    """Resolve a scene for ``engine`` (which matters only to ``dt = "auto"`` for ciamarra:
    the NumPy engine runs the exact law, LAMMPS its gran/hooke mapping).

    Raises :class:`SceneError` naming a key when a derived quantity -- a mass, the number of
    disks or wall disks, the timestep, the number of steps, the energy limit -- overflows or
    is out of reach (:func:`check_derived`)."""
    check_derived(scene)
    try:
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            system = build_system(scene)
    except Exception as exc:
        if _is_arithmetic(exc):
            raise _fail(scene, _SIZE_KEYS + _MASS_KEYS, f"placing the disks overflowed "
                        f"({type(exc).__name__}: {exc}); give physical sizes") from None
        raise
    if system.n == 0:
        p = scene.particles
        key = "particles.packing_fraction" if p.packing_fraction else "particles.count"
        raise SceneError(key, _value(scene, key), "gives no disk at all, and the domain has "
                         "no walls: there is nothing to simulate")
    try:
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            law, notes = law_for(scene, system)
            if scene.run.dt == "auto":
                zeta = overdamping(law, system, engine)
                if zeta > MAX_AUTO_DAMPING:
                    from lammpsgran.timestep import stability_bound
                    bound = stability_bound(law.kn, law.gamma_n, smallest_m_eff(system))
                    raise _fail(scene, ("contact.gamma_n", "particles.density", "contact.kn",
                                        "particles.thickness", "particles.diameters"),
                                f"makes the contact {zeta:.3g} times critically damped: two "
                                "disks then never part, and dt = \"auto\", which times a "
                                f"collision, cannot; give run.dt (the damped stability bound "
                                f"is {bound:.3g} s: half of it is safe)")
                dt, rule, details = auto_dt(law, system, scene.run.accuracy, engine)
                notes["dt_rule"] = rule
                notes["dt_auto"] = details
                notes["dt_conservative"] = conservative_dt(law, system)[0]
            else:
                dt = float(scene.run.dt)
                notes["dt_rule"] = "given"
    except Exception as exc:
        if _is_arithmetic(exc):
            raise _fail(scene, _LAW_KEYS, f"the contact time and timestep derived from it "
                        f"overflow ({type(exc).__name__}: {exc}); give physical constants") \
                from None
        raise
    if not (TINY < dt < math.inf):
        if scene.run.dt != "auto":
            raise SceneError("run.dt", scene.run.dt, f"must be more than {TINY:g} s")
        raise _fail(scene, _LAW_KEYS, f"the automatic timestep comes out as {dt!r} s")
    if law.is_granular and scene.contact.mu > MAX_LAMMPS_MU:
        raise SceneError("contact.mu", scene.contact.mu, f"must be at most {MAX_LAMMPS_MU:g} "
                         "(LAMMPS's gran pair styles refuse more)")
    if scene.run.steps:
        steps = scene.run.steps
        if steps > MAX_STEPS:
            raise SceneError("run.steps", steps, f"must be at most {MAX_STEPS} (one LAMMPS run)")
    else:
        n = scene.run.duration / dt
        if not n <= MAX_STEPS:
            key = "run.duration" if scene.run.dt != "auto" or scene.run.duration > 1e3 \
                else blame(scene, ("run.duration", "run.accuracy", "contact.kn"))
            raise SceneError(key, _value(scene, key),
                             f"run.duration = {scene.run.duration:g} s at dt = {dt:.4g} s is "
                             f"{n:.3g} steps; at most {MAX_STEPS} in one run")
        steps = max(1, round(n))
    dump_every = scene.run.dump_every or max(1, steps // 100)
    with np.errstate(over="ignore", invalid="ignore"):
        scale = energy_scale(system, law, scene.gravity)
    limit = ENERGY_LIMIT_FACTOR * scale
    if not (TINY < limit < math.inf):
        raise _fail(scene, ("particles.speed", "run.gravity", "walls.inner_omega",
                            "contact.epsilon", "particles.density", "particles.thickness"),
                    f"the run's energy scale (kinetic, gravitational, the wheel's, LJ) is "
                    f"{scale:g} J, which overflows the blow-up guard; give physical values")
    return Plan(scene=scene, system=system, law=law, dt=dt, steps=steps, dump_every=dump_every,
                gravity=tuple(scene.gravity), energy_limit=limit, notes=notes)
