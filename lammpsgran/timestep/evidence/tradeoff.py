"""Speed against accuracy: error against cost for each contact law, engine, integrator and dt.

``lammpsgran tradeoff SCENE [--integrators LIST|all]`` runs the scene with every registered
contact law on both engines (the NumPy engine with each integrator asked for; LAMMPS runs
velocity Verlet only) over a range of timesteps and writes ``tradeoff.csv``, the chart
``tradeoff.png`` (error against cost, log-log, one curve per method, the accuracy/cost
frontier of each law drawn through the cheapest points) and ``winners.md`` (which method is
cheapest at each accuracy, :func:`winners`).  SCENE may also be :data:`DENSE_SCENE`
(``dense-couette``: ~150 disks sheared in a small annulus, beside the two-disk collision).

Every registered law takes part (:data:`LAWS`, read from :mod:`lammpsgran.laws`), each with
its example ``[contact]`` table (:attr:`~lammpsgran.laws.ContactLaw.example`: seed
constants for the Hooke family, a soft LJ, photoelastic polyurethane for Hertz-Mindlin; a
law of the user's own with its declared defaults).

Error, by what the scene is:

* **a binary collision** (two free disks, no walls, e.g. ``two-disk``), a contact law: the
  larger of the relative errors of the restitution and of the contact time against the
  *exact* law at the collision's impact speed (``ciamarra``: the loading-only law, which
  LAMMPS runs as the ``gran/ciamarra`` plugin; under the ``gran/hooke`` fallback the
  contact-time error would not vanish as dt shrinks -- that floor is the mapping's price);
  a potential (Lennard-Jones): the relative energy drift ``max |E - E0| / KE0``.
* **anything else** (a many-disk scene): the largest position difference at the end of a
  short run (20 contact times) against the same engine with velocity Verlet at
  ``dt_min/16``, in mean diameters (the flow is chaotic: over so short a window the
  difference is still the integration error's, not chaos's).

Cost: wall time per simulated second (the run's loop time), and ns per atom-step, from a
separate run without per-step dumps (the accuracy runs dump every step to time contacts).

A sustained flow is judged on its averaged observables instead, against their statistical
floor: ``tradeoff SCENE --from-converge converge.json`` (:mod:`.tradeoff_flow`) draws that
chart from ``lammpsgran converge`` evidence without running anything.
"""

from __future__ import annotations

import csv
import math
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lammpsgran.scene.model import load_scene
from lammpsgran.engines import ENGINE_NAMES, engine_class
from lammpsgran.integrators import DEFAULT as DEFAULT_INTEGRATOR
from lammpsgran.laws import REGISTRY
from lammpsgran.setup.system import FREE
from lammpsgran.plotting import save_figure


class _Laws:
    """The registered laws, read when asked (a law registered later takes part too)."""

    def __iter__(self):
        return iter(tuple(REGISTRY))

    def __len__(self):
        return len(REGISTRY)

    def __repr__(self):
        return repr(tuple(REGISTRY))


LAWS = _Laws()
ENGINES = ENGINE_NAMES


def law_table(law: str) -> dict:
    """The ``[contact]`` table the sweep runs ``law`` with (its declared example)."""
    return REGISTRY[law].example_table()
FRACTIONS = (1 / 200, 1 / 100, 1 / 50, 1 / 25, 1 / 12, 1 / 6)
#: a dense sheared flow, small enough for the NumPy engine: ~150 disks at packing fraction
#: 0.75 between a fixed ring and a turning wheel (the couette scene scaled down; 0.8 does not
#: pack this close to the walls)
DENSE_SCENE = "dense-couette"
DENSE = {
    "name": DENSE_SCENE,
    "description": "The couette scene scaled down to ~150 disks for the trade-off sweep.",
    "domain": {"shape": "annulus", "inner_radius": 0.03, "outer_radius": 0.065},
    "walls": {"kind": "ghost", "spacing": "tangent", "diameter": 0.008, "inner_omega": 2.0},
    "particles": {"packing_fraction": 0.75, "diameters": [0.0074, 0.0089],
                  "fractions": [0.6, 0.4], "seed": 3},
    "contact": {"model": "ciamarra", "kn": 3200.0, "gamma_n": 10000.0, "gamma_t": 8000.0,
                "mu": 0.28},
    "run": {"dt": "auto", "duration": 0.05},
}


@dataclass
class Point:
    """One measured case of the sweep (a row of ``tradeoff.csv``): the ``law``, ``engine``
    and ``integrator``; ``dt`` [s] and ``dt_over_unit``, dt over the law's time unit for the
    scene's stiffest pair (:meth:`~lammpsgran.laws.base.ContactLaw.time_unit`: a contact
    time, or a potential's oscillation period); ``error`` of kind ``error_kind`` (module
    docstring; NaN, kind ``"unstable"``, for a run whose status is not ``ok``); the cost
    ``wall_per_sim_s`` [wall s per simulated s] and ``ns_per_atom_step`` [ns]; the run's
    manifest ``status``."""

    law: str
    engine: str
    dt: float
    dt_over_unit: float
    error: float
    error_kind: str
    wall_per_sim_s: float
    ns_per_atom_step: float
    status: str
    integrator: str = DEFAULT_INTEGRATOR

    @property
    def method(self) -> str:
        """``engine/integrator`` (``"numpy/leapfrog"``): a curve of the chart."""
        return f"{self.engine}/{self.integrator}"


def _scene_with_law(scene, law: str, overrides) -> dict:
    from lammpsgran.scene.model import apply_overrides, scene_data
    data = scene_data(DENSE if scene == DENSE_SCENE else scene)
    data["contact"] = law_table(law)
    return apply_overrides(data, list(overrides or []))


def _is_collision(plan) -> bool:
    s = plan.system
    return int(np.sum(s.role == FREE)) == 2 and s.n == 2


def _time_unit(plan) -> float:
    return plan.law.time_unit(plan.stiffest)


def _collision_window(plan) -> float:
    """Time from the start to 3 contact times after the disks first touch."""
    s = plan.system
    dx = s.x[1] - s.x[0]
    d = float(np.hypot(*dx))
    closing = float(-np.dot(s.v[1] - s.v[0], dx / d))
    gap = d - float(s.radius.sum())
    t0 = gap / closing if closing > 0 else 0.0
    return t0 + 3 * _time_unit(plan)


def _run(data, engine, out: Path, dt: float, steps: int, dump_every: int,
         integrator: str = DEFAULT_INTEGRATOR) -> tuple[dict, object]:
    from lammpsgran.engines.orchestrator import prepare, run_plan
    d = {**data, "run": {**data.get("run", {}), "dt": dt, "steps": steps,
                         "dump_every": dump_every, "integrator": integrator}}
    d["run"].pop("duration", None)
    plan, out = prepare(d, out, engine=engine)
    return run_plan(plan, out, engine=engine, progress=False), plan


TIMING_REPEATS = 3


def _timed(data, engine, out: Path, dt: float, steps: int,
           integrator: str = DEFAULT_INTEGRATOR) -> float:
    """Best of :data:`TIMING_REPEATS` run times [s] without per-step dumps: the engine's own
    loop time where it reports one (LAMMPS's "Loop time", no setup, the manifest's
    ``timings.loop_time``), else its integration time."""
    best = math.inf
    for _ in range(TIMING_REPEATS):
        m, _plan = _run(data, engine, out, dt, steps, steps, integrator)
        timings = m.timings
        t = timings.get("loop_time", timings.get("run_time", m.wall_time))
        best = min(best, t)
    return best


def collision_observables(rundir) -> tuple[float, float]:
    """``(e, t_c [s])`` of a binary collision from its first and last frames (both in free
    flight): the restitution ``-u_out / u_in`` of the approach rate along the line of
    centres, and the time between the zero-overlap crossings of the incoming and the
    outgoing free-flight lines -- the definition :mod:`lammpsgran.timestep` bounds, which does
    not depend on where the dump frames fall."""
    from lammpsgran.rundir.reader import Run
    run = Run(rundir)
    frames = iter(run.frames())
    f0 = next(frames)
    f1 = f0
    for f1 in frames:
        pass
    dt = run.dt

    def line(f):
        d = f.x[1] - f.x[0]
        r = float(np.hypot(*d))
        n = d / r
        overlap = float(f.radius[0] + f.radius[1]) - r
        rate = -float(np.dot(f.v[1] - f.v[0], n))       # d(overlap)/dt
        return f.step * dt, overlap, rate

    t0, d0, u0 = line(f0)
    t1, d1, u1 = line(f1)
    return -u1 / u0, (t1 - d1 / u1) - (t0 - d0 / u0)


def _collision_error(plan, rundir: Path) -> tuple[float, str]:
    from lammpsgran.rundir.format import read_thermo
    law, pair = plan.law, plan.stiffest
    if not law.touching:
        t = read_thermo(rundir)
        e = t["ke_trans"] + t["ke_rot"] + t["pe"]
        return float(np.max(np.abs(e - e[0])) / max(t["ke_trans"][0], 1e-300)), "energy drift"
    e, tc = collision_observables(rundir)
    e_th, tc_th = law.collision(pair)
    err = max(abs(e - e_th) / e_th, abs(tc - tc_th) / tc_th)
    return err, "max(restitution, contact time) error"


def _trajectory_error(a: Path, b: Path, diameter: float) -> float:
    from lammpsgran.rundir.format import iter_frames
    fa = list(iter_frames(a))[-1]
    fb = list(iter_frames(b))[-1]
    return float(np.max(np.abs(fa.x - fb.x)) / diameter)


def sweep(scene, *, laws=LAWS, engines=ENGINES, fractions=FRACTIONS, overrides=None,
          workdir: Path | None = None, progress=None,
          integrators=(DEFAULT_INTEGRATOR,)) -> list[Point]:
    """Run every (law, engine, integrator, dt) case; returns the measured points.  Each
    engine runs the integrators it can (``engine.runs``; LAMMPS: velocity Verlet only)."""
    from lammpsgran.plan import make_plan
    points: list[Point] = []
    tmp = tempfile.TemporaryDirectory() if workdir is None else None
    root = Path(workdir or tmp.name)
    try:
        for law in laws:
            data = _scene_with_law(scene, law, overrides)
            plan0 = make_plan(load_scene({**data, "run": {**data.get("run", {}),
                                                          "dt": 1.0}}))
            unit = _time_unit(plan0)
            collision = _is_collision(plan0)
            diameter = 2 * float(np.mean(plan0.system.radius))
            window = _collision_window(plan0) if collision else 20 * unit
            for engine in engines:
                ref = None
                if not collision:
                    dt_ref = min(fractions) * unit / 16
                    n_ref = max(1, round(window / dt_ref))
                    ref = root / f"{law}-{engine}-ref"
                    _run(data, engine, ref, dt_ref, n_ref, n_ref)
                schemes = tuple(i for i in integrators if engine_class(engine).runs(i)) \
                    or (DEFAULT_INTEGRATOR,)
                for integ in schemes:
                    for frac in fractions:
                        dt = frac * unit
                        steps = max(1, round(window / dt))
                        tag = root / f"{law}-{engine}-{integ}-{frac:.5f}"
                        m, plan = _run(data, engine, tag, dt, steps,
                                       1 if collision else steps, integ)
                        if m.status != "ok":
                            points.append(Point(law, engine, dt, frac, math.nan, "unstable",
                                                math.nan, math.nan, m.status, integ))
                            if progress:
                                progress(points[-1])
                            continue
                        if collision:
                            err, kind = _collision_error(plan, tag)
                        else:
                            err, kind = _trajectory_error(tag, ref, diameter), \
                                "position difference vs dt/16 [diameters]"
                        run_time = _timed(data, engine, root / f"{tag.name}-timing", dt, steps,
                                          integ)
                        points.append(Point(law, engine, dt, frac, err, kind,
                                            run_time / (steps * dt),
                                            1e9 * run_time / (steps * plan.system.n),
                                            m.status, integ))
                        if progress:
                            progress(points[-1])
    finally:
        if tmp is not None:
            tmp.cleanup()
    return points


def frontier(points: list[Point]) -> dict[str, list[Point]]:
    """The accuracy/cost frontier of each law: the points no other point of that law beats
    on both error and cost (sorted by cost)."""
    out = {}
    for law in sorted({p.law for p in points}):
        pts = sorted((p for p in points if p.law == law and math.isfinite(p.error)
                      and math.isfinite(p.wall_per_sim_s)), key=lambda p: (p.wall_per_sim_s,
                                                                          p.error))
        front, best = [], math.inf
        for p in pts:
            if p.error < best:
                front.append(p)
                best = p.error
        out[law] = front
    return out


ACCURACY_LEVELS = (0.1, 0.03, 0.01, 0.003, 0.001, 1e-4)


def winners(points: list[Point], levels=ACCURACY_LEVELS) -> list[dict]:
    """Per law and accuracy level: the cheapest measured point whose error is within it,
    and how much dearer the cheapest point of every other method is (None: no point of
    that method reaches the level)."""
    rows = []
    methods = sorted({p.method for p in points})
    for law in sorted({p.law for p in points}):
        for level in levels:
            ok = [p for p in points if p.law == law and math.isfinite(p.error)
                  and p.error <= level and math.isfinite(p.wall_per_sim_s)]
            if not ok:
                continue
            best = min(ok, key=lambda p: p.wall_per_sim_s)
            others = {}
            for m in methods:
                mine = [p for p in ok if p.method == m]
                others[m] = (min(p.wall_per_sim_s for p in mine) / best.wall_per_sim_s
                             if mine else None)
            rows.append({"law": law, "accuracy": level, "winner": best.method,
                         "dt": best.dt, "error": best.error, "cost": best.wall_per_sim_s,
                         "relative_cost": others})
    return rows


def winners_markdown(rows: list[dict]) -> str:
    """:func:`winners` as a Markdown table (cost of each method relative to the winner)."""
    if not rows:
        return "no point met any accuracy level\n"
    methods = sorted({m for r in rows for m in r["relative_cost"]})
    head = "| law | error within | cheapest | dt [s] | cost [s/s] | " + \
        " | ".join(methods) + " |"
    lines = [head, "|" + "---|" * (5 + len(methods))]
    for r in rows:
        rel = [("-" if r["relative_cost"][m] is None else f"{r['relative_cost'][m]:.2g}x")
               for m in methods]
        lines.append(f"| {r['law']} | {r['accuracy']:g} | {r['winner']} | {r['dt']:.3g} | "
                     f"{r['cost']:.3g} | " + " | ".join(rel) + " |")
    return "\n".join(lines) + "\n"


def write_csv(points: list[Point], path: Path) -> Path:
    """Write ``points`` to ``path`` as CSV, one column per :class:`Point` field in field
    order; returns ``path``."""
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(list(Point.__dataclass_fields__))
        for p in points:
            w.writerow([getattr(p, k) for k in Point.__dataclass_fields__])
    return path


def read_csv(path: Path) -> list[Point]:
    """The points of a CSV :func:`write_csv` wrote (a file without the ``integrator``
    column reads as the default integrator's)."""
    with open(path) as fh:
        rows = list(csv.DictReader(fh))
    out = []
    for r in rows:
        out.append(Point(r["law"], r["engine"], float(r["dt"]), float(r["dt_over_unit"]),
                         float(r["error"]), r["error_kind"], float(r["wall_per_sim_s"]),
                         float(r["ns_per_atom_step"]), r["status"],
                         r.get("integrator") or DEFAULT_INTEGRATOR))
    return out


def chart(points: list[Point], path: Path, title: str = "") -> Path:
    """Error against cost (wall seconds per simulated second), log-log, a curve per method.
    With one integrator: one panel, a colour per law.  With several: a panel per law, a
    colour per method (engine/integrator), and the law's accuracy/cost frontier in grey."""
    from lammpsgran.plotting import pyplot
    plt = pyplot()
    if len({p.integrator for p in points}) <= 1:
        return _chart_laws(points, path, title, plt)
    laws = [l for l in LAWS if any(p.law == l for p in points)]
    cols = min(2, len(laws))
    rows = -(-len(laws) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(6.2 * cols, 4.4 * rows), squeeze=False)
    methods = sorted({p.method for p in points})
    color = {m: f"C{k}" for k, m in enumerate(methods)}
    fronts = frontier(points)
    for ax, law in zip(axes.flat, laws):
        for m in methods:
            pts = sorted((p for p in points if p.law == law and p.method == m
                          and math.isfinite(p.error) and p.error > 0),
                         key=lambda p: p.wall_per_sim_s)
            if pts:
                ax.loglog([p.wall_per_sim_s for p in pts], [p.error for p in pts], "o-",
                          color=color[m], ms=4, lw=1.2, label=m)
            bad = [p for p in points if p.law == law and p.method == m
                   and not math.isfinite(p.error)]
            if bad:
                ax.plot([], [], "x", color=color[m], label=f"{m}: {len(bad)} unstable")
        f = [p for p in fronts.get(law, []) if p.error > 0]
        if f:
            ax.step([p.wall_per_sim_s for p in f], [p.error for p in f], where="post",
                    color="0.5", lw=4, alpha=0.35, zorder=0, label="frontier")
        ax.set_title(law, fontsize=9)
        ax.set_xlabel("cost: wall-clock seconds per simulated second", fontsize=8)
        ax.set_ylabel("error", fontsize=8)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=6)
    for ax in list(axes.flat)[len(laws):]:
        ax.axis("off")
    kinds = sorted({p.error_kind for p in points if p.error_kind != "unstable"})
    fig.suptitle((title or "speed against accuracy") + "\nerror: " + "; ".join(kinds),
                 fontsize=9)
    fig.tight_layout()
    save_figure(fig, path, dpi=120, tight=False)
    return path


def _chart_laws(points: list[Point], path: Path, title: str, plt) -> Path:
    fig, ax = plt.subplots(figsize=(7.5, 5))
    # a colour per registered law (Hertz-Mindlin and a user's own law included)
    colors = {law: f"C{k % 10}" for k, law in enumerate(LAWS)}
    marks = {"lammps": ("o", "-"), "numpy": ("s", "--")}
    for law in LAWS:
        for engine in ENGINES:
            pts = [p for p in points if p.law == law and p.engine == engine
                   and math.isfinite(p.error) and p.error > 0]
            if not pts:
                continue
            pts.sort(key=lambda p: p.wall_per_sim_s)
            mk, ls = marks[engine]
            ax.loglog([p.wall_per_sim_s for p in pts], [p.error for p in pts], ls, marker=mk,
                      color=colors[law], label=f"{law} / {engine}", ms=4)
            p = max(pts, key=lambda q: q.dt)
            ax.annotate(f"dt = t/{1 / p.dt_over_unit:.0f}", (p.wall_per_sim_s, p.error),
                        fontsize=6, xytext=(3, 3), textcoords="offset points", color=colors[law])
    kinds = sorted({p.error_kind for p in points if p.error_kind != "unstable"})
    ax.set_xlabel("cost: wall-clock seconds per simulated second")
    ax.set_ylabel("error: " + "; ".join(kinds), fontsize=8)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, ncol=2)
    ax.set_title(title or "speed against accuracy", fontsize=10)
    save_figure(fig, path, dpi=120)
    return path
