"""A validated scene resolved into what an engine runs: the System, the law (and the walls'
own law), dt and steps.

Both engines take a :class:`Plan`, so they start from the same arrays with the same numbers;
the LAMMPS deck and the NumPy engine differ only in how they apply the physics.  A plan does
not depend on which engine will run it: every law runs exactly on both (ciamarra in LAMMPS
as lammpsgran's own pair style; where that cannot be built, LAMMPS's fallback runs at the
plan's dt and says what it costs, :mod:`lammpsgran.engines.lammps.styles`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from lammpsgran.integrators import DEFAULT as DEFAULT_INTEGRATOR
from lammpsgran.laws import ContactLaw, Pair, law_class, make_law
from lammpsgran.setup.packing import build_system
from lammpsgran.rundir.format import DumpSpec
from lammpsgran.scene.kind import FLOW_MIN_DISKS
from lammpsgran.scene.model import Scene, SceneError
from lammpsgran.scene.schema import check_run_length
from lammpsgran.setup.system import FREE, WALL, WHEEL, System

__all__ = ["Plan", "make_plan", "judge_flow", "impact_speed", "pairs", "stiffest",
           "smallest_m_eff", "reference_pair", "reference_m_eff", "law_for", "walls_for",
           "conservative_dt", "overdamping", "auto_dt", "integrator_for", "energy_scale",
           "settle_plan", "AUTO_DT_FRACTION", "SETTLE_AUTO_CHUNKS", "ENERGY_LIMIT_FACTOR",
           "MAX_AUTO_DAMPING", "MIN_IMPACT_SPEED", "FLOW_MIN_FREE", "FLOW_MIN_CONTACT_TIMES"]

AUTO_DT_FRACTION = 50      # dt = t_c / 50 for the Hooke family when run.dt = "auto"
SETTLE_AUTO_CHUNKS = 100   # run.settle = "auto": this many quench chunks of t_c / 2 each
ENERGY_LIMIT_FACTOR = 1e3  # a run whose KE exceeds this times its energy scale has blown up

MAX_AUTO_DAMPING = 10.0    # dt = "auto" times a collision; beyond 10x critical damping
                           # (gamma_n / 2 w0) the disks stick and the search walks down to its
                           # floor (5 s at 19x, 35 s at 600x on two-disk, measured)


@dataclass
class Plan:
    """What an engine runs: the scene, its System (the arrays both engines start from), the
    contact law of the grains and, with ``[walls.contact]``, the law of the pairs of a free
    disk and a wall or wheel disk (``wall_law``; None: the grains' law for every pair), dt
    [s], the number of steps, the dump interval, gravity [m/s^2], the kinetic energy [J] past
    which the run has blown up, notes for the manifest (how dt was chosen, the material
    derivation, the settling stage...), what the dumps hold and the settling stage.
    ``stiffest`` is the pair (law and :class:`~lammpsgran.laws.Pair`) that binds dt."""

    scene: Scene
    system: System
    law: ContactLaw
    dt: float
    steps: int
    dump_every: int
    gravity: tuple[float, float]
    energy_limit: float
    notes: dict = field(default_factory=dict)
    dump: DumpSpec = field(default_factory=DumpSpec)   # what the dumps hold (run.dump)
    settle_steps: int = 0      # steps of the settling stage before step 0 (run.settle)
    settle_every: int = 0      # quench interval: free velocities and spins zeroed this often
    wall_law: ContactLaw | None = None
    stiffest: Pair | None = None

    @property
    def duration(self) -> float:
        """The simulated time the plan covers [s]: ``dt * steps`` (the settling stage not
        counted)."""
        return self.dt * self.steps

    @property
    def reference(self) -> Pair:
        """The scene's typical pair (:func:`reference_pair`), as the notes record it."""
        r = self.notes.get("reference_pair")
        return Pair(**r) if r else reference_pair(self.system)

    @property
    def laws(self) -> tuple[ContactLaw, ...]:
        """The laws that act: the grains', and the walls' own when there is one."""
        return (self.law,) if self.wall_law is None else (self.law, self.wall_law)


#: the slowest impact a law whose collision depends on the speed is timed at [m/s] (a scene
#: at rest still settles)
MIN_IMPACT_SPEED = 0.01


def impact_speed(scene: Scene, system: System, law: ContactLaw | None = None
                 ) -> tuple[float, str]:
    """The approach speed [m/s] of the fastest impact the scene is expected to have, for the
    laws whose collision depends on it (:attr:`~lammpsgran.laws.ContactLaw.speed_dependent`:
    Hertz's contact is shorter and stiffer the faster the impact; the Lennard-Jones energy
    error is measured at it) and ``why``: the largest of twice the free disks' rms speed (two
    such disks meeting head-on), the wheel's rim speed, and the speed of a fall from the
    domain's height under gravity, ``sqrt(2 |g| h)``; for a speed-dependent ``law`` at least
    :data:`MIN_IMPACT_SPEED` (0 stays 0 for the others: a potential's pair released at rest
    is timed by its oscillation)."""
    free = system.role == FREE
    v_rms = float(np.sqrt(np.mean(np.sum(system.v[free] ** 2, axis=1)))) if free.any() else 0.0
    parts = {"twice the free disks' rms speed": 2.0 * v_rms}
    wheel = system.role == WHEEL
    if wheel.any():
        parts["the wheel's rim speed"] = float(np.max(np.hypot(*system.v[wheel].T)))
    g = math.hypot(*scene.gravity)
    if g > 0:
        xlo, xhi, ylo, yhi = system.box
        parts["a fall from the domain's height"] = math.sqrt(2.0 * g * max(xhi - xlo,
                                                                          yhi - ylo))
    what, v = max(parts.items(), key=lambda kv: kv[1])
    if v < MIN_IMPACT_SPEED and law is not None and law.speed_dependent:
        return MIN_IMPACT_SPEED, f"the floor {MIN_IMPACT_SPEED} m/s ({what}: {v:.3g} m/s)"
    return v, f"{what}: {v:.4g} m/s"


def pairs(system: System, speed: float = 0.0) -> dict[str, Pair]:
    """The kinds of pair a contact can form, each at its lightest (the stiffest of its kind
    for the laws here): two of the lightest free disks (``"grains"``), the lightest free disk
    against the lightest wheel disk (``"wheel"``) and against a frozen wall disk (``"wall"``,
    ``m_eff`` = the free disk's mass: LAMMPS's fix freeze rule).  ``speed``: the impact
    speed they carry (:func:`impact_speed`)."""
    role = system.role
    m_free, r_free = system.mass[role == FREE], system.radius[role == FREE]
    if len(m_free) == 0:
        k = int(np.argmin(system.mass))
        return {"grains": Pair(float(system.mass[k]), float(system.radius[k]) / 2, speed)}
    k = int(np.argmin(m_free))
    m, r = float(m_free[k]), float(r_free[k])
    out = {"grains": Pair(m / 2 if len(m_free) > 1 else m, r / 2, speed)}
    for name, role_id in (("wheel", WHEEL), ("wall", WALL)):
        sel = role == role_id
        if not sel.any():
            continue
        j = int(np.argmin(system.mass[sel]))
        mw, rw = float(system.mass[sel][j]), float(system.radius[sel][j])
        m_eff = m if role_id == WALL else m * mw / (m + mw)
        out[name] = Pair(m_eff, r * rw / (r + rw), speed)
    return out


def stiffest(system: System, law: ContactLaw, wall_law: ContactLaw | None = None,
             speed: float = 0.0) -> tuple[ContactLaw, Pair, str]:
    """The contact that binds dt: ``(law, pair, kind)`` with the highest frequency of the
    law's stability mode (:meth:`~lammpsgran.laws.ContactLaw.stability_mode`) among the
    kinds of :func:`pairs`, each under its own law (the walls' where ``[walls.contact]``
    gives one).  Without a wall law, a frozen wall never binds a linear law (its ``m_eff``
    is a whole disk's), as before 0.2.0: only the grains and the wheel are candidates."""
    cands = pairs(system, speed)
    if wall_law is None:
        cands.pop("wall", None)
    best = None
    for kind, pair in cands.items():
        lw = law if kind == "grains" or wall_law is None else wall_law
        w = lw.stability_mode(pair)[0]
        if best is None or w > best[0]:
            best = (w, lw, pair, kind)
    return best[1], best[2], best[3]


def smallest_m_eff(system: System) -> float:
    """The lightest pair a contact can form (two of the lightest free disks, or the lightest
    free disk against a wheel disk): the ``m_eff`` [kg] of :func:`pairs`' grains or wheel."""
    p = pairs(system)
    return min(q.m_eff for k, q in p.items() if k != "wall")


def reference_pair(system: System, speed: float = 0.0) -> Pair:
    """The typical free-free pair (mean free mass / 2, mean radius / 2): the contact time a
    flow is judged in, the settling chunks, a fallback's mapping."""
    free = system.role == FREE
    m = system.mass[free] if free.any() else system.mass
    r = system.radius[free] if free.any() else system.radius
    return Pair(float(m.mean()) / 2, float(r.mean()) / 2, speed)


def reference_m_eff(system: System) -> float:
    """The ``m_eff`` [kg] of :func:`reference_pair`."""
    return reference_pair(system).m_eff


def _law_params(scene: Scene, cls) -> dict:
    """The scene's values of the parameters ``cls`` keeps (a material parameter from
    ``[contact.material]``)."""
    c = scene.contact
    out = {}
    for p in cls.parameters:
        if p.record:
            out[p.name] = c.material[p.name] if p.table == "material" else getattr(c, p.name)
    return out


def law_for(scene: Scene, system: System) -> tuple[ContactLaw, dict]:
    """The scene's contact law with everything that depends on the system fixed (a spring-
    dashpot law's constants from ``[contact.material]``, whatever the law prepares for the
    typical pair); notes for the manifest."""
    c = scene.contact
    cls = law_class(c.model)
    notes: dict = {}
    params = _law_params(scene, cls)
    if getattr(cls, "linearises_material", False) and c.material:
        from lammpsgran.elastic.forcelaw import hooke_from_material
        r = 0.5 * scene.mean_diameter
        mat = hooke_from_material(c.material["youngs_modulus"], c.material["poisson_ratio"],
                                  c.material["restitution"], r, scene.particles.thickness,
                                  scene.particles.density, model=c.model)
        params.update({k: mat[k] for k in ("kn", "kt", "gamma_n") if k in cls.recorded()})
        notes["material"] = {k: v for k, v in mat.items() if k != "derivation"}
        notes["material_derivation"] = mat.get("derivation", "")
    law = make_law(c.model, **params)
    notes.update(law.prepare(reference_pair(system)))
    return law, notes


def walls_for(scene: Scene, law: ContactLaw) -> tuple[ContactLaw, ContactLaw | None]:
    """``(grains' law, walls' law)``: with ``[walls.contact]``, the law's form for walls of
    their own (:meth:`~lammpsgran.laws.ContactLaw.with_walls`) and the same with the table's
    parameters for free-disk/wall-disk pairs; without it ``(law, None)`` (every pair has the
    grains' law, and the engines run exactly what they ran before ``[walls.contact]``
    existed)."""
    given = dict(scene.walls.contact or {})
    if not given:
        return law, None
    law = law.with_walls()
    return law, law.replace(**given)


def conservative_dt(law: ContactLaw, system: System, pair: Pair | None = None
                    ) -> tuple[float, str]:
    """The fixed rule of thumb ``t_c / 50`` (Lennard-Jones: ``T / 50`` of the small oscillation
    about the potential minimum) of the stiffest pair -- what ``dt = "auto"`` is measured
    against."""
    pair = pair or pairs(system)["grains"]
    unit = law.time_unit(pair)
    what = "t_c" if law.touching else "T"
    how = (f"t_c = {unit:.4g} s at m_eff = {pair.m_eff:.4g} kg" if law.touching else
           f"T = 2 pi sqrt(m_eff/U''(r_min)) = {unit:.4g} s")
    return unit / AUTO_DT_FRACTION, f"{what}/{AUTO_DT_FRACTION}, {how}"


def overdamping(law: ContactLaw, pair: Pair) -> float:
    """The damping ratio ``gamma / (2 w)`` of the law's stability mode for ``pair``, for a
    law whose dashpot acts in both phases (0 for a loading-only dashpot, which always
    rebounds, and for a potential): beyond :data:`MAX_AUTO_DAMPING` two disks never part."""
    if not law.touching or getattr(law, "loading_only", False):
        return 0.0
    w, gamma = law.stability_mode(pair)
    return gamma / (2.0 * w)


def auto_dt(law: ContactLaw, pair: Pair, accuracy: float = 0.01,
            integrator: str = DEFAULT_INTEGRATOR) -> tuple[float, str, dict]:
    """``run.dt = "auto"``: the largest dt whose worst-phase relative errors of the stiffest
    contact's observables (``pair``, at its impact speed) meet ``accuracy`` with
    ``integrator`` (:mod:`lammpsgran.timestep`)."""
    from lammpsgran.timestep import NoStableStep, accurate_dt
    try:
        res = accurate_dt(law, pair, accuracy, integrator=integrator)
    except NoStableStep as exc:
        raise SceneError(exc.key, exc.value, exc.allowed) from None
    return res["dt"], f"auto: {res['rule']}", res


def integrator_for(scene: Scene) -> str:
    """The time integrator the scene asks for (``run.integrator``).  Whether an engine runs
    it is the engine's capability (``Engine.runs``), checked by the orchestrator before
    anything is planned."""
    from lammpsgran.integrators import DEFAULT
    return getattr(scene.run, "integrator", DEFAULT)
# a flow: at least as many free disks as make the analyses treat a scene as a flow (one
# rule for "many disks", lammpsgran.scene.kind) ...
FLOW_MIN_FREE = FLOW_MIN_DISKS
FLOW_MIN_CONTACT_TIMES = 200    # ... over a run of at least this many contact times


def judge_flow(scene: Scene, system: System, law: ContactLaw, dt_estimate: float
               ) -> tuple[bool, str]:
    """Is ``scene`` a *sustained flow* (``run.dt_rule = "auto"`` then takes the flow rule,
    :func:`lammpsgran.timestep.flow_dt`) or a collision scene (the per-collision rule)?

    The rule: a scene is a sustained flow when **all four** hold --

    1. its law has contacts with a duration (``law.touching``; a Lennard-Jones gas is
       judged by its collisions' energy error);
    2. it has at least :data:`FLOW_MIN_FREE` free disks, the threshold at which
       :func:`lammpsgran.scene.kind.scene_kind` calls a scene a flow (what it measures are
       averages over many disks, not one collision's outcome);
    3. something keeps it moving: a wall that moves (wheel disks with a velocity) or gravity;
    4. the run lasts at least :data:`FLOW_MIN_CONTACT_TIMES` contact times of the typical
       pair (``run.duration``, or ``run.steps`` times ``dt_estimate``, the collision rule's
       dt), so its observables are time averages over many collisions.

    Everything else (two-disk, bounce, rest, lj-pair, lj-gas) keeps the per-collision rule.
    Returns ``(is_flow, why)``, ``why`` naming each criterion with its value."""
    n_free = int(np.sum(system.role == FREE))
    wheel = system.role == WHEEL
    moving = bool(wheel.any() and (np.any(system.v[wheel] != 0) or
                                   np.any(system.omega[wheel] != 0)))
    gravity = bool(np.any(np.asarray(scene.gravity, float) != 0))
    duration = scene.run.duration or scene.run.steps * dt_estimate
    speed = impact_speed(scene, system, law)[0]
    t_c = law.time_unit(reference_pair(system, speed)) if law.touching else math.nan
    contacts = duration / t_c if law.touching else 0.0
    drive = " and ".join(w for w, on in (("a turning wheel", moving), ("gravity", gravity))
                         if on)
    disks = f"{n_free} free disk{'s' if n_free != 1 else ''}"
    checks = [
        (law.touching, "granular contacts" if law.touching else
         "not a contact law (its collisions are judged by their energy error)"),
        (n_free >= FLOW_MIN_FREE, disks if n_free >= FLOW_MIN_FREE else
         f"{disks} (a flow needs >= {FLOW_MIN_FREE})"),
        (bool(drive), f"driven by {drive}" if drive else "no drive (no turning wheel, no "
                                                          "gravity)"),
        (contacts >= FLOW_MIN_CONTACT_TIMES,
         f"a run of {contacts:.3g} contact times" if contacts >= FLOW_MIN_CONTACT_TIMES else
         f"a run of {contacts:.3g} contact times (a flow needs >= {FLOW_MIN_CONTACT_TIMES})"),
    ]
    if not law.touching:
        checks[3] = (False, "no contact time")
    is_flow = all(ok for ok, _ in checks)
    # a flow: every criterion; a collision scene: the ones it misses
    why = "; ".join(text for ok, text in checks if ok == is_flow)
    return is_flow, ("a sustained flow: " if is_flow else "a collision scene: ") + why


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
    own = free.sum() * law.energy_scale()        # a potential's well depth per disk
    return max(ke0, M * g * span, 0.5 * M * v_wheel**2, own, 0.5 * M * 0.01**2, 1e-30)


def settle_plan(scene: Scene, system: System, law: ContactLaw, dt: float) -> tuple[int, int,
                                                                                dict]:
    """``run.settle`` resolved: ``(steps, every, note)``.

    The settling stage is a *quench* with the wheel still: the free disks are integrated with
    the scene's own law and walls, and every ``every`` steps their velocities and spins are
    set to zero (LAMMPS: ``run N every M "velocity ..." "set ..."``; the NumPy engine does the
    same, chunk by chunk, each chunk starting with a run's setup).  ``every`` is half the
    contact time of the typical pair (``t_c / 2``: an overlap released from rest turns its
    spring energy into motion in about that time, so zeroing then removes most of it; the
    contact damping takes the rest).  Without it a generated packing's residual overlaps
    (up to ``setup.packing.TARGET_OVERLAP`` of a diameter) are released when the wheel
    starts: a burst of kinetic energy larger than the sheared flow's, decaying over tenths of
    a second.  Such a scene's packing is also relaxed further before the run
    (:data:`lammpsgran.setup.packing.SETTLED_TARGET_OVERLAP`), so the stage has little left
    to do except near jamming.  ``"auto"``: :data:`SETTLE_AUTO_CHUNKS` chunks for an annulus
    whose wheel turns and whose disks are a generated packing at rest (the sheared scenes),
    none otherwise; a number [s] is rounded to whole chunks (at least one when > 0)."""
    from lammpsgran.setup.packing import relax_target, settled_start
    want = scene.run.settle
    if not settled_start(scene) or not np.any(system.role == FREE):
        return 0, 0, {}
    t_c = law.time_unit(reference_pair(system, impact_speed(scene, system, law)[0]))
    every = max(1, int(round(0.5 * t_c / dt)))
    if want == "auto":
        chunks = SETTLE_AUTO_CHUNKS
        rule = (f"auto: {SETTLE_AUTO_CHUNKS} chunks of t_c/2 (a sheared annulus with a "
                "generated packing at rest)")
    else:
        chunks = max(1, int(round(float(want) / (every * dt))))
        rule = f"given: {float(want):.4g} s in whole chunks of t_c/2"
    steps = chunks * every
    return steps, every, {"steps": steps, "every": every, "chunks": chunks,
                          "packing_target_overlap": relax_target(scene),
                          "duration": steps * dt, "t_c": t_c, "rule": rule,
                          "how": "quench with the wheel still: free-disk velocities and "
                                 f"spins zeroed every {every} steps ({every * dt:.3g} s = "
                                 "t_c/2), the scene's own law and walls; then t = 0"}


def _collision_dt(scene, law, pair, integrator, notes) -> float:
    zeta = overdamping(law, pair)
    if zeta > MAX_AUTO_DAMPING:
        from lammpsgran.timestep import law_bound
        bound = law_bound(law, pair, integrator)
        raise SceneError("contact.gamma_n", scene.contact.gamma_n,
                         f"makes the contact {zeta:.3g} times critically damped: two disks "
                         "then never part, and dt = \"auto\", which times a collision, "
                         f"cannot; give run.dt (the damped stability bound is {bound:.3g} "
                         "s: half of it is safe)")
    dt, rule, details = auto_dt(law, pair, scene.run.accuracy, integrator)
    notes["dt_rule"] = rule
    notes["dt_auto"] = details
    notes["dt_conservative"] = conservative_dt(law, None, pair)[0]
    return dt


def _auto_dt(scene, system, law, pair, integrator, notes) -> float:
    """``run.dt = "auto"`` under ``run.dt_rule``: the collision rule (:func:`auto_dt`), or
    for a sustained flow (:func:`judge_flow`, or ``dt_rule = "flow"``) the larger of the flow
    rule (:func:`lammpsgran.timestep.flow_dt`) and the collision rule's dt -- a flow never
    gets a smaller step than one collision needs.  ``law`` and ``pair``: the contact that
    binds (:func:`stiffest`).  ``notes["dt_choice"]`` says which rule chose dt and why;
    ``notes["dt_rule"]`` is its one line (check, manifest, report)."""
    from lammpsgran.timestep import NoStableStep, flow_dt
    asked = scene.run.dt_rule
    dt_col = _collision_dt(scene, law, pair, integrator, notes)
    is_flow, why = judge_flow(scene, system, law, dt_col)
    if asked == "collision" or (asked == "auto" and not is_flow):
        notes["dt_choice"] = {"rule": "collision", "asked": asked, "why": why if asked == "auto"
                              else "run.dt_rule = \"collision\" (" + why + ")",
                              "collision_dt": dt_col}
        notes["dt_rule"] = f"auto, collision rule ({notes['dt_choice']['why']}): " + \
            notes["dt_rule"].removeprefix("auto: ")
        return dt_col
    try:
        fl = flow_dt(law, pair, integrator=integrator)
    except NoStableStep as exc:
        raise SceneError(exc.key, exc.value, exc.allowed) from None
    dt = max(fl["dt"], dt_col)
    reason = why if asked == "auto" else "run.dt_rule = \"flow\" (" + why + ")"
    notes["dt_choice"] = {"rule": "flow", "asked": asked, "why": reason, "flow": fl,
                          "collision_dt": dt_col, "speedup": dt / dt_col}
    notes["dt_rule"] = (f"auto, flow rule ({reason}): {fl['rule']}"
                        + (" = the collision rule's dt, which is larger" if dt > fl["dt"]
                           else f"; {dt / dt_col:.3g}x the collision rule's {dt_col:.3g} s "
                                "(run.dt_rule = \"collision\" for that)"))
    return dt


def make_plan(scene: Scene) -> Plan:
    """Resolve a validated scene into what an engine runs (the same plan for every engine:
    each runs every law exactly).  Whether an engine runs the scene's ``run.integrator`` is
    the engine's capability, checked before this
    (:func:`lammpsgran.engines.check_integrator`).

    The steps, in order: the integrator; the :class:`~lammpsgran.setup.system.System` (walls
    built, disks placed or packed); the contact law and, with ``[walls.contact]``, the walls'
    own; the stiffest pair at the scene's impact speed; dt (given, or ``"auto"``: the flow
    rule for a sustained flow, else the per-collision accuracy rule, see
    :mod:`lammpsgran.timestep`); the steps (``run.steps`` or ``run.duration / dt``, within one
    LAMMPS ``run``); the dump interval (``run.dump_every``, 0: about 100 frames); the energy
    limit past which a run counts as blown up; the settling stage.

    Parameters
    ----------
    scene : lammpsgran.scene.model.Scene
        A validated scene (:func:`lammpsgran.load_scene`).

    Returns
    -------
    Plan
        With ``notes`` recording every choice for the manifest (``dt_rule``,
        ``dt_auto.predicted_errors``, the stiffest and reference pairs, ``settle``).

    Raises
    ------
    lammpsgran.scene.SceneError
        The scene gives no disk, or its run is longer than one LAMMPS ``run``.

    Examples
    --------
    >>> from lammpsgran import load_scene
    >>> from lammpsgran.plan import make_plan
    >>> plan = make_plan(load_scene("two-disk"))
    >>> plan.system.n, plan.law.name
    (2, 'hooke')
    >>> plan.notes["dt_rule"].split(",")[0]     # how dt was chosen, for the manifest
    'auto'
    >>> round(plan.dt * plan.steps, 6) == round(plan.duration, 6)
    True
    """
    integrator = integrator_for(scene)
    system = build_system(scene)
    if system.n == 0:
        p = scene.particles
        key = "particles.packing_fraction" if p.packing_fraction else "particles.count"
        raise SceneError(key, getattr(p, key.split(".")[1]), "gives no disk at all, and the "
                         "domain has no walls: there is nothing to simulate")
    law, notes = law_for(scene, system)
    law, wall_law = walls_for(scene, law)
    notes["integrator"] = integrator
    speed, why = impact_speed(scene, system, law)
    ref = reference_pair(system, speed)
    notes["reference_pair"] = {"m_eff": ref.m_eff, "r_eff": ref.r_eff, "speed": ref.speed}
    bind_law, pair, kind = stiffest(system, law, wall_law, speed)
    notes["stiffest_pair"] = {"kind": kind, "m_eff": pair.m_eff, "r_eff": pair.r_eff,
                              "impact_speed": speed, "impact_speed_rule": why}
    if wall_law is not None:
        notes["wall_law"] = wall_law.to_dict()
    if scene.run.dt == "auto":
        dt = _auto_dt(scene, system, bind_law, pair, integrator, notes)
    else:
        dt = float(scene.run.dt)
        notes["dt_rule"] = "given"
    steps = check_run_length(scene, dt)   # duration / dt within one LAMMPS run
    dump_every = scene.run.dump_every or max(1, steps // 100)
    limit = ENERGY_LIMIT_FACTOR * energy_scale(system, law, scene.gravity)
    settle_steps, settle_every, settle_note = settle_plan(scene, system, law, dt)
    if settle_note:
        notes["settle"] = settle_note
    return Plan(scene=scene, system=system, law=law, dt=dt, steps=steps, dump_every=dump_every,
                gravity=tuple(scene.gravity), energy_limit=limit, notes=notes,
                dump=DumpSpec.of(scene.run.dump), settle_steps=settle_steps,
                settle_every=settle_every, wall_law=wall_law, stiffest=pair)
