"""A timestep charted against statistical error: ``lammpsgran converge SCENE``.

::

    lammpsgran converge couette --replicas 4 --budget 600 --set run.duration=4 --out conv

**The ladder.**  The scene runs at a ladder of timesteps: the per-collision dt
(``run.dt_rule = "collision"``) and :data:`LADDER_FRACTIONS` of the stiffest pair's
stability bound (:func:`lammpsgran.timestep.law_bound`), or ``dts`` given.  Each dt runs
``replicas`` independent packings (``particles.seed`` = the scene's seed + 0 ..
replicas-1), and every dt starts from the *same* packings: the ladder's rows differ by dt
only.  (A sheared dense flow is chaotic: trajectories from one state part within a fraction
of a second, so the common start removes the packing-to-packing spread of the initial
state, not the flow's own noise.)  The runs are one sweep (:mod:`.sweep`: Dask workers,
resumable, ``OUT/ladder/``); each run is summarised by
:func:`lammpsgran.analysis.summary.summarize`, the observables ``analyze`` reports.

**Errors, per observable.**  At each dt, over the replicas: the mean, the replica spread
``s`` (sample standard deviation of one run's value) and the rms block error of one run
(``<name>_err``, block averaging over time); ``understatement = s / block`` says how much
the block errors understate the run-to-run spread.  The statistical error of one run is the
spread pooled over the ladder, ``sigma`` (dt changes the flow's noise far less than four
replicas resolve).  The systematic error: velocity Verlet's half-step dashpot is first order
in ``gamma dt`` (DESIGN.md), so the means are fitted with ``a + C dt`` (weights: replicas);
``a`` is the dt -> 0 value and ``sys(dt) = sqrt(C^2 + sigma_C^2) dt`` (the rms of the
slope given its error: a slope the ladder does not resolve still counts with its error, so a
noisy ladder cannot claim a small systematic error), or the resolved part of the raw
difference from the smallest dt (``|mean - mean_ref| - its error``) where that is larger
(a departure from first order).

**The budget.**  ``budget`` [s of wall time] spent on independent runs like these buys
``n = budget / W(dt)`` of them (``W`` the wall time of one run at dt: its steps, settling
included, times the median time per step over the whole ladder; setup left out), so
``stat(dt) = sigma sqrt(W(dt) / budget)``, exactly for independent replicas (and for one
longer run when the window exceeds the flow's correlation time).
``total(dt) = sqrt(sys(dt)^2 + stat(dt)^2)``, relative to ``|a|``.  Each observable's best
dt minimises it over the ladder (dts at or above an unstable one, or above
:data:`~lammpsgran.timestep.FLOW_MARGIN` of it, excluded); the **recommended dt** is the
smallest of those (the most demanding observable governs).

Writes ``OUT/converge.json`` (the evidence: every number above, the recommended dt and its
fraction of the stability bound, the law the engine ran (:func:`law_as_run`), the command) and ``OUT/converge.png`` (each observable
against dt with replica and block error bars, and the total error against dt at the budget).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from lammpsgran.sweep import SweepError, read_table, sweep
from lammpsgran.engines import DEFAULT_ENGINE  # noqa: E402
from lammpsgran.plotting import save_figure

EVIDENCE_FILE, CHART_FILE, LADDER_DIR = "converge.json", "converge.png", "ladder"
#: the ladder below the stability bound (with the per-collision dt in front)
LADDER_FRACTIONS = (1 / 32, 1 / 16, 1 / 8, 1 / 4, 1 / 2)
DT_KEY = "run.dt"
DEFAULT_BUDGET = 600.0
#: observables a flow's summary reports (``lammpsgran.analysis.summary``) that a closed cell
#: keeps constant are skipped when their spread is zero
CONSTANT_TOL = 1e-12


def default_observables(annulus: bool) -> list[str]:
    """The ``analyze`` observables (:mod:`lammpsgran.analysis.summary`)."""
    from lammpsgran.analysis.summary import ANNULUS_KEYS, BASE_KEYS
    return list(BASE_KEYS) + (list(ANNULUS_KEYS) if annulus else [])


def ladder(scene, set=(), engine: str = DEFAULT_ENGINE, fractions=LADDER_FRACTIONS) -> dict:
    """The default ladder of ``scene``: ``{"dts", "collision_dt", "stability_bound",
    "m_eff", "flow_dt"}`` [s] -- the per-collision dt, then ``fractions`` of the stiffest
    pair's stability bound with the scene's integrator (the same on every engine: each runs
    the law exactly; ``engine`` is checked to run that integrator); rounded to 4 digits."""
    from lammpsgran.engines import check_integrator
    from lammpsgran.plan import make_plan, stiffest
    from lammpsgran.scene import load_scene
    from lammpsgran.integrators import DEFAULT as DEFAULT_INTEGRATOR
    from lammpsgran.timestep import law_bound
    plan = make_plan(load_scene(scene, list(set) + ['run.dt="auto"',
                                                    'run.dt_rule="collision"']))
    integrator = check_integrator(engine, plan.notes.get("integrator", DEFAULT_INTEGRATOR))
    law, pair, _ = stiffest(plan.system, plan.law, plan.wall_law,
                            plan.notes["stiffest_pair"]["impact_speed"])
    bound = law_bound(law, pair, integrator)
    dts = sorted({float(f"{plan.dt:.4g}")} | {float(f"{f * bound:.4g}") for f in fractions})
    return {"dts": dts, "collision_dt": plan.dt, "stability_bound": bound,
            "m_eff": pair.m_eff}


def run_cost(rundir) -> float | None:
    """The wall time [s] of one run that scales with its number of steps: the loop and the
    settling stage (``manifest.json`` timings), not the setup or the packing generation
    (cached after the first dt of a packing)."""
    m = _manifest(rundir)
    t = m.timings if m is not None else {}
    if not _finite(t.get("loop_time")):
        return None
    return float(t["loop_time"]) + float(t.get("settle_time") or 0.0)


def run_steps(rundir) -> int | None:
    """Steps of one run, the settling stage's included."""
    m = _manifest(rundir)
    if m is None or not m.steps:
        return None
    return int(m.steps) + int((m.notes.get("settle") or {}).get("steps", 0))


def law_as_run(rundir) -> str | None:
    """The contact law one run's engine integrated, from its ``manifest.json``: the law's
    model exactly (in LAMMPS through the pair-style plugin it needs), or LAMMPS's stock
    fallback when that plugin was unavailable (``notes.lammps_plugin``, e.g. ciamarra as the
    gran/hooke mapping); None without a manifest.  Evidence measured with a fallback is
    evidence about the fallback."""
    m = _manifest(rundir)
    model = m.law.get("model") if m is not None else None
    if not model:
        return None
    from lammpsgran.engines import ENGINE_NAMES, engine_class
    from lammpsgran.engines.lammps.plugins import PluginStatus
    engine = m.engine
    plugin = PluginStatus.of(m.notes.get("lammps_plugin"))
    if plugin is None or engine not in ENGINE_NAMES or not engine_class(engine).loads_plugins:
        return f"{model}, as the {engine} engine runs it"
    if plugin.available:
        return f"{model}, exactly (LAMMPS pair style {plugin.style}, the plugin)"
    why = plugin.warning.split("; install")[0] or \
        f"the {plugin.style} plugin is unavailable: LAMMPS runs its stock fallback"
    return f"{model} run by LAMMPS through its fallback ({' '.join(why.split())})"


def _manifest(rundir):
    """The run's manifest as written, or None (no readable manifest.json)."""
    from lammpsgran.rundir.manifest import read_manifest
    try:
        return read_manifest(rundir)
    except (OSError, ValueError, TypeError):
        return None


def _finite(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def evaluate(rows: list[dict], observables: list[str], budget: float,
             collision_dt: float | None = None, stability_bound: float | None = None) -> dict:
    """The evidence from a ladder's results table (module docstring): ``rows`` with
    ``run.dt``, ``status``, ``wall_time`` and each observable with its ``_err``.  Returns
    the JSON-ready dict written to ``converge.json``."""
    from lammpsgran.timestep import FLOW_MARGIN
    if not (_finite(budget) and budget > 0):
        raise SweepError("--budget", budget, "must be a wall time > 0 [s]")
    dts = sorted({float(r[DT_KEY]) for r in rows})
    bad = sorted({float(r[DT_KEY]) for r in rows if r.get("status") != "ok"})
    unstable = sorted({float(r[DT_KEY]) for r in rows if r.get("status") == "unstable"})
    limit = FLOW_MARGIN * unstable[0] if unstable else math.inf
    usable = [d for d in dts if d not in bad and d <= limit]
    if len(usable) < 2:
        raise SweepError("ladder", dts, "needs at least two timesteps whose runs all finished "
                         f"ok (not ok: {bad})")
    by_dt = {d: [r for r in rows if float(r[DT_KEY]) == d and r.get("status") == "ok"]
             for d in usable}
    measured = {d: float(np.median([r.get("cost") or r["wall_time"] for r in by_dt[d]]))
                for d in usable}
    # the cost model: steps x one time per step, the median over every run of the ladder (a
    # shared machine's load moves single runs by 2x; the per-dt medians are kept beside it
    # to show whether a step's cost depends on dt, e.g. through neighbour-list builds)
    per_step = {d: [r["cost"] / r["steps_total"] for r in by_dt[d]
                    if r.get("cost") and r.get("steps_total")] for d in usable}
    pooled = [x for v in per_step.values() for x in v]
    if pooled:
        t_step = float(np.median(pooled))
        wall = {d: t_step * float(np.median([r["steps_total"] for r in by_dt[d]]))
                for d in usable}
    else:
        t_step, wall = math.nan, measured
    out_obs: dict = {}
    for name in observables:
        per = []
        for d in usable:
            vals = np.array([r[name] for r in by_dt[d] if _finite(r.get(name))], float)
            errs = np.array([r.get(f"{name}_err") for r in by_dt[d]
                             if _finite(r.get(name)) and _finite(r.get(f"{name}_err"))], float)
            n = len(vals)
            s = float(np.std(vals, ddof=1)) if n > 1 else math.nan
            block = float(np.sqrt(np.mean(errs**2))) if len(errs) else math.nan
            per.append({"dt": d, "n": n, "mean": float(np.mean(vals)) if n else math.nan,
                        "replica_std": s, "replica_se": s / math.sqrt(n) if n > 1 else math.nan,
                        "block_err": block,
                        "understatement": s / block if block > 0 and math.isfinite(s)
                        else math.nan,
                        "values": vals.tolist()})
        ok = [p for p in per if p["n"] > 1]
        dof = sum(p["n"] - 1 for p in ok)
        if len(ok) < 2 or dof < 1:
            out_obs[name] = {"per_dt": per, "skipped": "fewer than two timesteps with two "
                             "finite replicas"}
            continue
        sigma = math.sqrt(sum((p["n"] - 1) * p["replica_std"] ** 2 for p in ok) / dof)
        x = np.array([p["dt"] for p in ok])
        y = np.array([p["mean"] for p in ok])
        w = np.array([p["n"] for p in ok], float)
        if sigma <= CONSTANT_TOL * max(1.0, float(np.max(np.abs(y)))):
            out_obs[name] = {"per_dt": per, "skipped": "constant (no spread between replicas "
                             "or timesteps)", "value": float(np.mean(y))}
            continue
        xb = float(np.sum(w * x) / np.sum(w))
        sxx = float(np.sum(w * (x - xb) ** 2))
        slope = float(np.sum(w * (x - xb) * (y - np.sum(w * y) / np.sum(w))) / sxx)
        a = float(np.sum(w * y) / np.sum(w) - slope * xb)
        slope_err = sigma / math.sqrt(sxx)
        chi2 = float(np.sum(w * (y - a - slope * x) ** 2) / sigma**2)
        scale = abs(a) if abs(a) > 0 else abs(float(np.mean(y)))
        ref = ok[0]
        for p in per:
            if p["n"] < 2:
                continue
            diff = p["mean"] - ref["mean"]
            diff_err = sigma * math.sqrt(1 / p["n"] + 1 / ref["n"])
            sys_fit = math.hypot(slope, slope_err) * p["dt"]
            sys_raw = max(0.0, abs(diff) - diff_err)
            sysv = max(sys_fit, sys_raw)
            stat = sigma * math.sqrt(wall[p["dt"]] / budget)
            p.update(diff=diff, diff_err=diff_err, within_noise=abs(diff) <= 2 * diff_err,
                     systematic=sysv, systematic_rel=sysv / scale, statistical=stat,
                     statistical_rel=stat / scale, total=math.hypot(sysv, stat),
                     total_rel=math.hypot(sysv, stat) / scale)
        best = min((p for p in per if "total" in p), key=lambda p: p["total"])
        und = [p["understatement"] for p in ok if math.isfinite(p["understatement"])]
        out_obs[name] = {
            "per_dt": per, "sigma": sigma, "sigma_rel": sigma / scale,
            "fit": {"dt0_value": a, "slope": slope, "slope_err": slope_err, "order": 1,
                    "chi2_per_dof": chi2 / max(1, len(ok) - 2)},
            "understatement_median": float(np.median(und)) if und else math.nan,
            "best_dt": best["dt"], "best_total_rel": best["total_rel"]}
    judged = {k: v for k, v in out_obs.items() if "best_dt" in v}
    if not judged:
        raise SweepError("--observables", observables, "none could be judged (no replica "
                         "spread: give --replicas >= 2)")
    governing = min(judged, key=lambda k: (judged[k]["best_dt"], k))
    rec = judged[governing]["best_dt"]
    res = {"budget": budget, "dts": dts, "usable_dts": usable, "not_ok_dts": bad,
           "unstable_dts": unstable, "wall_time": {repr(d): wall[d] for d in usable},
           "measured_wall_time": {repr(d): measured[d] for d in usable},
           "time_per_step": t_step,
           "time_per_step_by_dt": {repr(d): float(np.median(v)) if v else None
                                   for d, v in per_step.items()},
           "observables": out_obs, "recommended_dt": rec, "governing_observable": governing,
           "collision_dt": collision_dt, "stability_bound": stability_bound}
    near = [d for d in usable if collision_dt and abs(d / collision_dt - 1) < 1e-3]
    if near:    # the collision dt is on the ladder: what the recommendation saves
        res["cost_ratio_vs_collision"] = wall[near[0]] / wall[rec]
    if stability_bound:
        res["recommended_fraction_of_bound"] = rec / stability_bound
    return res


def converge(scene, observables=None, budget: float = DEFAULT_BUDGET, out="converge", *,
             set=(), replicas: int = 4, dts=None, fractions=LADDER_FRACTIONS,
             engine: str = DEFAULT_ENGINE, np: int = 1, workers=None, scheduler=None, client=None,
             force: bool = False, progress: bool = False, log=None, command: str = "") -> dict:
    """Run (or resume) the ladder of ``scene`` into ``OUT/ladder`` and write the evidence
    ``OUT/converge.json`` and chart ``OUT/converge.png``; returns the evidence.

    ``observables``: names of :func:`lammpsgran.analysis.summary.summarize` keys (default:
    all of them); ``budget`` [s of wall time]; ``replicas`` >= 2 packings per dt; ``dts`` [s]
    instead of the default ladder (:func:`ladder`); the rest as in :func:`.sweep.sweep`."""
    from lammpsgran.scene import load_scene
    say = log or (lambda line: None)
    if isinstance(replicas, bool) or not isinstance(replicas, int) or replicas < 2:
        raise SweepError("--replicas", replicas, "must be a whole number >= 2 (the "
                         "statistical error is the spread between replicas)")
    if not (_finite(budget) and budget > 0):
        raise SweepError("--budget", budget, "must be a wall time > 0 [s]")
    base = load_scene(scene, list(set))
    annulus = base.domain.shape == "annulus"
    allowed = default_observables(annulus)
    observables = list(observables or allowed)
    for o in observables:
        if o not in allowed:
            raise SweepError("--observables", o, "must be among " + ", ".join(allowed))
    lad = ladder(scene, set, engine, fractions)
    if dts:
        dts = sorted(float(d) for d in dts)
        if any(not (_finite(d) and d > 0) for d in dts) or len(dts) < 2:
            raise SweepError("--dts", dts, "give at least two timesteps > 0 [s]")
    else:
        dts = lad["dts"]
    out = Path(out)
    say(f"converge: {len(dts)} timesteps x {replicas} replicas of {base.name} "
        f"({', '.join(f'{d:.3g}' for d in dts)} s)")
    sweep(scene, {DT_KEY: dts}, out / LADDER_DIR, set=list(set), seeds=replicas,
          engine=engine, np=np, workers=workers, scheduler=scheduler, client=client,
          force=force, progress=progress, log=log)
    rows = [dict(r, cost=run_cost(out / LADDER_DIR / r["run"]),
                 steps_total=run_steps(out / LADDER_DIR / r["run"]))
            for r in read_table(out / LADDER_DIR)]
    res = evaluate(rows, observables, budget, lad["collision_dt"], lad["stability_bound"])
    import tomllib
    res.update(identity=flow_identity(tomllib.loads(base.to_toml())))
    first_ok = next((r["run"] for r in rows if r.get("status") == "ok"), None)
    res.update(law_as_run=law_as_run(out / LADDER_DIR / first_ok) if first_ok else None)
    res.update(scene=base.name, set=list(set), engine=engine, replicas=replicas,
               seeds=[base.particles.seed + r for r in range(replicas)],
               duration=base.run.duration, command=command, m_eff=lad["m_eff"],
               ladder_dir=str((out / LADDER_DIR).resolve()))
    out.mkdir(parents=True, exist_ok=True)
    (out / EVIDENCE_FILE).write_text(json.dumps(_clean(res), indent=1))
    chart(res, out / CHART_FILE)
    return res


def _clean(v):
    """NaN and infinities as null (strict JSON)."""
    if isinstance(v, float):
        return v if math.isfinite(v) else None
    if isinstance(v, dict):
        return {k: _clean(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_clean(x) for x in v]
    return v


#: keys a ladder varies, or that do not change which flow it is
_FREE_KEYS = {"name": None, "description": None,
              "run": ("dt", "dt_rule", "accuracy", "duration", "steps", "dump_every",
                      "checkpoint_every", "dump"), "particles": ("seed",)}


def flow_identity(scene: dict) -> dict:
    """A resolved scene (``scene.toml`` as a dict) without what a ladder varies (dt, its
    rule, seed, run length, output): two runs with equal identities are the same flow, so
    one's timestep evidence applies to the other."""
    out = {}
    for sec, val in scene.items():
        drop = _FREE_KEYS.get(sec, ())
        if drop is None:
            continue
        out[sec] = {k: v for k, v in val.items() if k not in drop} if isinstance(val, dict) \
            else val
    return out


def load_evidence(path) -> dict:
    """A ``converge.json`` (a file or the directory holding it)."""
    path = Path(path)
    if path.is_dir():
        path = path / EVIDENCE_FILE
    return json.loads(path.read_text())


def timestep_error(evidence: dict, name: str, dt: float) -> dict | None:
    """The timestep's contribution to observable ``name`` at ``dt`` [s] from the evidence:
    ``{"systematic", "systematic_rel", "dt0_value", "slope", "slope_err"}`` (the first-order
    fit's ``sqrt(C^2 + sigma_C^2) dt``), or None when the evidence does not
    judge ``name`` or ``dt`` lies outside its ladder (check the flow first:
    :func:`flow_identity`)."""
    o = (evidence.get("observables") or {}).get(name) or {}
    fit = o.get("fit")
    dts = evidence.get("usable_dts") or []
    if not fit or not dts or not (0 < dt <= 1.0001 * max(dts)):
        return None
    sysv = math.hypot(fit["slope"], fit["slope_err"]) * dt
    scale = abs(fit["dt0_value"]) or 1.0
    return {"systematic": sysv, "systematic_rel": sysv / scale,
            "dt0_value": fit["dt0_value"], "slope": fit["slope"], "slope_err": fit["slope_err"]}


def table(res: dict) -> str:
    """The ladder as text: per observable and dt, mean +- replica s.e., replica spread
    against block error, systematic and statistical error at the budget."""
    lines = [f"{res['scene']}: {len(res['usable_dts'])} timesteps x {res['replicas']} replicas "
             f"(seeds {res['seeds']}), budget {res['budget']:g} s of wall time"]
    lines.append(f"{'dt [s]':>10s} {'wall/run':>9s} {'measured':>9s} {'us/step':>8s}")
    for d in res["usable_dts"]:
        k = repr(d)
        ps = (res.get("time_per_step_by_dt") or {}).get(k)
        lines.append(f"{d:10.3g} {res['wall_time'][k]:8.1f}s "
                     f"{res.get('measured_wall_time', {}).get(k, math.nan):8.1f}s "
                     f"{1e6 * ps if ps else math.nan:8.1f}")
    for name, o in res["observables"].items():
        if "skipped" in o:
            lines.append(f"\n{name}: skipped ({o['skipped']})")
            continue
        lines.append(f"\n{name}: replica spread {o['sigma']:.3g} per run "
                     f"({100 * o['sigma_rel']:.1f}%), replica spread / block error "
                     f"{o['understatement_median']:.2g} (median); dt -> 0: "
                     f"{o['fit']['dt0_value']:.4g}, slope {o['fit']['slope']:.3g} +- "
                     f"{o['fit']['slope_err']:.3g} per s")
        lines.append(f"{'dt [s]':>10s} {'mean':>11s} {'+- s.e.':>9s} {'spread':>9s} "
                     f"{'block':>9s} {'sys %':>7s} {'stat %':>7s} {'total %':>8s}")
        for p in o["per_dt"]:
            if "total" not in p:
                continue
            mark = " <" if p["dt"] == o["best_dt"] else ""
            lines.append(f"{p['dt']:10.3g} {p['mean']:11.4g} {p['replica_se']:9.2g} "
                         f"{p['replica_std']:9.2g} {p['block_err']:9.2g} "
                         f"{100 * p['systematic_rel']:7.2f} {100 * p['statistical_rel']:7.2f} "
                         f"{100 * p['total_rel']:8.2f}{mark}")
    lines.append(f"\nrecommended dt {res['recommended_dt']:.4g} s (governed by "
                 f"{res['governing_observable']})"
                 + (f" = {res['recommended_fraction_of_bound']:.3g} x the stability bound "
                    f"{res['stability_bound']:.3g} s" if res.get("stability_bound") else "")
                 + (f"; {res['cost_ratio_vs_collision']:.3g}x cheaper per run than the "
                    f"collision dt {res['collision_dt']:.3g} s"
                    if res.get("cost_ratio_vs_collision", 1.0) > 1.0 else ""))
    return "\n".join(lines)


def chart(res: dict, path) -> None:
    """Each observable against dt (replica s.e. and block-error bars, the first-order fit),
    and the total relative error against dt at the budget."""
    from lammpsgran.plotting import pyplot
    plt = pyplot()
    names = [k for k, o in res["observables"].items() if "skipped" not in o]
    cols = max(2, min(4, len(names)))
    rows = math.ceil(len(names) / cols)
    fig = plt.figure(figsize=(4.2 * cols, 3.4 * rows + 4.2))
    grid = fig.add_gridspec(rows + 1, cols, height_ratios=[1] * rows + [1.25])
    flat = [fig.add_subplot(grid[i // cols, i % cols]) for i in range(len(names))]
    flat.append(fig.add_subplot(grid[rows, :]))   # the total error: the whole last row
    rec = res["recommended_dt"]
    for ax, name in zip(flat, names):
        o = res["observables"][name]
        per = [p for p in o["per_dt"] if p["n"] > 1]
        x = np.array([p["dt"] for p in per])
        y = np.array([p["mean"] for p in per])
        ax.errorbar(x, y, yerr=[p["replica_se"] for p in per], fmt="o", color="C0", capsize=3,
                    label="mean +- replica s.e.")
        ax.errorbar(x * 1.08, y, yerr=[p["block_err"] / math.sqrt(p["n"]) for p in per],
                    fmt=".", color="C1", capsize=2, label="block error of the mean")
        for p in per:
            ax.plot([p["dt"]] * len(p["values"]), p["values"], "_", color="0.6", ms=6)
        xx = np.geomspace(x.min(), x.max(), 50)
        f = o["fit"]
        ax.plot(xx, f["dt0_value"] + f["slope"] * xx, "-", color="C2", lw=1,
                label="a + C dt fit")
        ax.axvline(rec, color="k", ls=":", lw=1)
        ax.set_xscale("log")
        ax.set_xlabel("dt [s]")
        und = o["understatement_median"]
        ax.set_title(f"{name} (replica spread / block error {und:.2g})" if und == und
                     else name, fontsize=8)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=6)
    ax = flat[len(names)]
    for k, name in enumerate(names):
        per = [p for p in res["observables"][name]["per_dt"] if "total_rel" in p]
        x = [p["dt"] for p in per]
        ax.loglog(x, [100 * p["total_rel"] for p in per], "o-", color=f"C{k}", ms=3,
                  label=name)
        ax.loglog(x, [100 * max(p["systematic_rel"], 1e-6) for p in per], ":", color=f"C{k}",
                  lw=1)
    ax.plot([], [], "k:", lw=1, label="systematic part")
    ax.axvline(rec, color="k", ls=":", lw=1, label=f"recommended {rec:.3g} s")
    if res.get("collision_dt"):
        ax.axvline(res["collision_dt"], color="C3", ls="--", lw=1,
                   label=f"collision dt {res['collision_dt']:.3g} s")
    if res.get("stability_bound"):
        ax.axvline(res["stability_bound"], color="k", lw=1.5,
                   label=f"stability bound {res['stability_bound']:.3g} s")
    ax.set_xlabel("dt [s]")
    ax.set_ylabel("total relative error [%]")
    ax.set_title(f"total error at a budget of {res['budget']:g} s wall time", fontsize=8)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))
    fig.suptitle(f"{res['scene']}: dt ladder, {res['replicas']} replicas (packings "
                 f"{res['seeds']}), {res.get('duration', 0):g} s runs", fontsize=10)
    fig.tight_layout()
    save_figure(fig, path, dpi=110, tight=False)
