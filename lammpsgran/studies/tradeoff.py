"""Speed against accuracy: error against cost for each contact law, engine and dt.

``lammpsgran tradeoff SCENE`` runs the scene with each of the four contact laws on both
engines over a range of timesteps and writes ``tradeoff.csv`` and the chart ``tradeoff.png``
(error against cost, log-log, one curve per law and engine).

Error, by what the scene is:

* **a binary collision** (two free disks, no walls, e.g. ``two-disk``), Hooke family: the
  larger of the relative errors of the restitution and of the contact time against the
  *exact* law (``ciamarra``: the loading-only law; LAMMPS runs its ``gran/hooke`` mapping, so
  its contact-time error does not vanish as dt shrinks -- that floor is the mapping's price);
  Lennard-Jones: the relative energy drift ``max |E - E0| / KE0``.
* **anything else** (a many-disk scene): the largest position difference at the end of a
  short run against the same engine at ``dt/16``, in mean diameters.

Cost: wall time per simulated second (the run's loop time), and ns per atom-step, from a
separate run without per-step dumps (the accuracy runs dump every step to time contacts).
"""

from __future__ import annotations

import csv
import math
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lammpsgran.scene.model import load_scene
from lammpsgran.setup.system import FREE

LAWS = ("hooke", "ciamarra", "cundall-strack", "lennard-jones")
ENGINES = ("lammps", "numpy")
# The contact table each law gets (seed constants for the Hooke family; a soft LJ).
LAW_TABLES = {
    "hooke": {"model": "hooke", "kn": 3200.0, "gamma_n": 2000.0, "gamma_t": 8000.0, "mu": 0.28},
    "ciamarra": {"model": "ciamarra", "kn": 3200.0, "gamma_n": 10000.0, "gamma_t": 8000.0,
                 "mu": 0.28},
    "cundall-strack": {"model": "cundall-strack", "kn": 3200.0, "gamma_n": 2000.0,
                       "gamma_t": 1000.0, "mu": 0.28},
    "lennard-jones": {"model": "lennard-jones", "epsilon": 1e-6},
}
FRACTIONS = (1 / 200, 1 / 100, 1 / 50, 1 / 25, 1 / 12, 1 / 6)


@dataclass
class Point:
    law: str
    engine: str
    dt: float
    dt_over_unit: float
    error: float
    error_kind: str
    wall_per_sim_s: float
    ns_per_atom_step: float
    status: str


def _scene_with_law(scene, law: str, overrides) -> dict:
    from lammpsgran.scene.model import apply_overrides, scene_data
    data = scene_data(scene)
    data["contact"] = dict(LAW_TABLES[law])
    return apply_overrides(data, list(overrides or []))


def _is_collision(plan) -> bool:
    s = plan.system
    return int(np.sum(s.role == FREE)) == 2 and s.n == 2


def _time_unit(plan) -> float:
    from lammpsgran.plan import smallest_m_eff
    return plan.law.time_unit(smallest_m_eff(plan.system))


def _collision_window(plan) -> float:
    """Time from the start to 3 contact times after the disks first touch."""
    s = plan.system
    dx = s.x[1] - s.x[0]
    d = float(np.hypot(*dx))
    closing = float(-np.dot(s.v[1] - s.v[0], dx / d))
    gap = d - float(s.radius.sum())
    t0 = gap / closing if closing > 0 else 0.0
    return t0 + 3 * _time_unit(plan)


def _run(data, engine, out: Path, dt: float, steps: int, dump_every: int) -> tuple[dict, object]:
    from lammpsgran.engines.orchestrator import prepare, run_plan
    d = {**data, "run": {**data.get("run", {}), "dt": dt, "steps": steps,
                         "dump_every": dump_every}}
    d["run"].pop("duration", None)
    plan, out, deck = prepare(d, out, engine=engine)
    return run_plan(plan, out, deck, engine=engine, progress=False), plan


TIMING_REPEATS = 3


def _timed(data, engine, out: Path, dt: float, steps: int) -> float:
    """Best of :data:`TIMING_REPEATS` run times [s] without per-step dumps: LAMMPS's own loop
    time (no setup), the NumPy engine's integration time."""
    import re
    best = math.inf
    for _ in range(TIMING_REPEATS):
        m, _plan = _run(data, engine, out, dt, steps, steps)
        t = m.get("timings", {}).get("run_time", m["wall_time"])
        log = out / "log.lammps"
        if engine == "lammps" and log.exists():
            hit = re.search(r"Loop time of ([\d.eE+-]+)", log.read_text())
            if hit:
                t = float(hit.group(1))
        best = min(best, t)
    return best


def collision_observables(rundir) -> tuple[float, float]:
    """``(e, t_c [s])`` of a binary collision from its first and last frames (both in free
    flight): the restitution ``-u_out / u_in`` of the approach rate along the line of
    centres, and the time between the zero-overlap crossings of the incoming and the
    outgoing free-flight lines -- the definition :mod:`lammpsgran.timestep` bounds, which does
    not depend on where the dump frames fall."""
    from lammpsgran import open_run
    run = open_run(rundir)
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
    from lammpsgran.plan import smallest_m_eff
    from lammpsgran.rundir.format import read_thermo
    law, m = plan.law, smallest_m_eff(plan.system)
    if not law.is_granular:
        t = read_thermo(rundir)
        e = t["ke_trans"] + t["ke_rot"] + t["pe"]
        return float(np.max(np.abs(e - e[0])) / max(t["ke_trans"][0], 1e-300)), "energy drift"
    e, tc = collision_observables(rundir)
    e_th, tc_th = law.collision(m)
    err = max(abs(e - e_th) / e_th, abs(tc - tc_th) / tc_th)
    return err, "max(restitution, contact time) error"


def _trajectory_error(a: Path, b: Path, diameter: float) -> float:
    from lammpsgran.rundir.format import iter_frames
    fa = list(iter_frames(a))[-1]
    fb = list(iter_frames(b))[-1]
    return float(np.max(np.abs(fa.x - fb.x)) / diameter)


def sweep(scene, *, laws=LAWS, engines=ENGINES, fractions=FRACTIONS, overrides=None,
          workdir: Path | None = None, progress=None) -> list[Point]:
    """Run every (law, engine, dt) case; returns the measured points."""
    from lammpsgran.plan import make_plan
    points: list[Point] = []
    tmp = tempfile.TemporaryDirectory() if workdir is None else None
    root = Path(workdir or tmp.name)
    try:
        for law in laws:
            data = _scene_with_law(scene, law, overrides)
            plan0 = make_plan(load_scene(data))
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
                for frac in fractions:
                    dt = frac * unit
                    steps = max(1, round(window / dt))
                    tag = root / f"{law}-{engine}-{frac:.5f}"
                    m, plan = _run(data, engine, tag, dt, steps, 1 if collision else steps)
                    if m["status"] != "ok":
                        points.append(Point(law, engine, dt, frac, math.nan, "unstable",
                                            math.nan, math.nan, m["status"]))
                        continue
                    if collision:
                        err, kind = _collision_error(plan, tag)
                    else:
                        err, kind = _trajectory_error(tag, ref, diameter), \
                            "position difference vs dt/16 [diameters]"
                    run_time = _timed(data, engine, root / f"{tag.name}-timing", dt, steps)
                    points.append(Point(law, engine, dt, frac, err, kind,
                                        run_time / (steps * dt),
                                        1e9 * run_time / (steps * plan.system.n), m["status"]))
                    if progress:
                        progress(points[-1])
    finally:
        if tmp is not None:
            tmp.cleanup()
    return points


def write_csv(points: list[Point], path: Path) -> Path:
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(list(Point.__dataclass_fields__))
        for p in points:
            w.writerow([getattr(p, k) for k in Point.__dataclass_fields__])
    return path


def read_csv(path: Path) -> list[Point]:
    with open(path) as fh:
        rows = list(csv.DictReader(fh))
    out = []
    for r in rows:
        out.append(Point(r["law"], r["engine"], float(r["dt"]), float(r["dt_over_unit"]),
                         float(r["error"]), r["error_kind"], float(r["wall_per_sim_s"]),
                         float(r["ns_per_atom_step"]), r["status"]))
    return out


def chart(points: list[Point], path: Path, title: str = "") -> Path:
    """Error against cost (wall seconds per simulated second), log-log, a curve per method."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7.5, 5))
    colors = {"hooke": "C0", "ciamarra": "C1", "cundall-strack": "C2", "lennard-jones": "C3"}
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
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)
    return path
