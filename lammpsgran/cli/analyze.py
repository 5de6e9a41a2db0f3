"""``lammpsgran analyze RUNDIR [--json] [--start T]`` prints the summary observables of a run
(:func:`lammpsgran.analysis.summary.summarize`), averaged from ``T`` [s] (default: the second
half of the run) to the last frame, each with its block-averaging error.  Exit status 0; 2
for a directory that is not a run or a ``--start`` outside the run's frames (the message
names the flag, the value and the allowed range).

``--json`` adds ``errors``: for each observable its ``statistical`` error and where it comes
from (``statistical_source``): the spread of the run's replicas when RUNDIR is one run of a
sweep with seeds (``replica_std`` of one run over ``replicas`` packings, and ``replica_mean``),
else its block error (``block``); and, when timestep evidence exists (``--evidence FILE``, a
``converge.json`` above RUNDIR, or the packaged ``lammpsgran/data/flow-dt.json``, when it
measured the same flow: the same resolved scene but for dt, seed and run length),
``timestep``: the systematic error the run's dt contributes
(:func:`lammpsgran.timestep.evidence.converge.timestep_error`) and ``timestep_source``.

A collision scene (fewer free disks than a flow, :mod:`lammpsgran.scene.kind`) is about its
collisions, not about averages over a packing: ``analyze`` then leads with the first binary
collision's restitution and contact time measured from the dumps
(:func:`lammpsgran.analysis.collision.first_collision`) beside the exact law's at that pair's
m_eff, and says why when there is none; the flow observables follow, marked as such
(``--json``: ``collision``, with ``measured``, ``exact`` and ``relative_error``, or
``reason``).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from lammpsgran.cli.common import EXIT_INPUT, EXIT_OK, error


def register(sub) -> None:
    """Add ``analyze`` to an argparse ``add_subparsers()`` object."""
    p = sub.add_parser(
        "analyze", help="summary observables of a run (packing fraction, coordination, "
                        "pressure, force tail; annuli: decay length, wheel torque and slip)",
        description="Averages over the steady part of a run directory of either engine, with "
                    "block-averaging errors. Pressure in N/m (2D; divide by "
                    "particles.thickness for Pa).")
    p.add_argument("rundir", metavar="RUNDIR", help="run directory (manifest.json, "
                   "scene.toml, traj.dump, contacts.dump)")
    p.add_argument("--json", action="store_true", help="print one JSON object (NaN as null)")
    p.add_argument("--start", type=float, default=None, metavar="T",
                   help="start of the averaging window [s] (default: half-way through)")
    p.add_argument("--evidence", default=None, metavar="FILE",
                   help="a converge.json (lammpsgran converge) for the timestep's error "
                        "(default: one above RUNDIR, or the packaged one for its scene)")
    p.set_defaults(func=cmd)


def cmd(args) -> int:
    from lammpsgran.analysis.base import AnalysisInputError
    from lammpsgran.analysis.summary import OBSERVABLES, summarize
    from lammpsgran.rundir.format import CONTACTS, TRAJ, dump_file
    path = Path(args.rundir)
    if not (path / "manifest.json").is_file():
        error(f"analyze: RUNDIR = {str(path)!r}: not a run directory (no manifest.json); give "
             "a directory written by `lammpsgran run`")
        return EXIT_INPUT
    if not dump_file(path, TRAJ).is_file() or not dump_file(path, CONTACTS).is_file():
        error(f"analyze: RUNDIR = {str(path)!r}: a run directory needs traj.dump and "
             "contacts.dump")
        return EXIT_INPUT
    if args.start is not None and not (math.isfinite(args.start) and args.start >= 0):
        error(f"analyze: --start = {args.start!r}: must be a time >= 0 [s]")
        return EXIT_INPUT
    try:
        s = summarize(path, start=args.start)
    except AnalysisInputError as exc:
        name = "--start" if exc.name == "start" else exc.name
        error(f"analyze: {name} = {exc.value!r}: {exc.allowed}")
        return EXIT_INPUT
    coll = collision_summary(path)
    if args.json:
        if coll is not None:
            s["collision"] = coll
        try:
            s["errors"] = error_budget(path, s, args.evidence)
        except (OSError, ValueError) as exc:
            error(f"analyze: --evidence = {args.evidence!r}: not a converge.json ({exc})")
            return EXIT_INPUT
        clean = _clean(s)
        print(json.dumps(clean, indent=2))
        return EXIT_OK
    if coll is not None:
        print(collision_text(path, coll))
        print("  (below: a packing's averages, which say little about a collision scene)")
    print(f"{path}: t = {s['t_start']:.4g} to {s['t_end']:.4g} s, {s['n_frames']} frames "
          "(errors: block averages over time)")
    for k, v in s.items():
        if k not in OBSERVABLES:       # the _err columns and the window's bookkeeping
            continue
        e = s.get(f"{k}_err", math.nan)
        unit, what = OBSERVABLES[k]
        print(f"  {k:18s} {v:12.5g} +- {e:<10.3g} {unit:6s} {what}")
    return EXIT_OK


def collision_summary(path: Path) -> dict | None:
    """For a collision scene, the first binary collision measured against the exact law of
    the law the engine ran (``lammpsgran.testing.measure.run_law``: ciamarra in LAMMPS is the
    plugin's exact law, or the fallback's mapping); None for a flow."""
    from lammpsgran.analysis.collision import first_collision
    from lammpsgran.rundir.reader import Run
    from lammpsgran.scene.kind import is_flow
    from lammpsgran.testing.measure import run_law
    run = Run(path)
    if is_flow(run.manifest.get("n_free", 0)):
        return None
    c = first_collision(run)
    if isinstance(c, str):
        return {"reason": c}
    law = run_law(run)
    out = {"measured": c.to_dict()}
    if law.touching:
        e, tc = law.collision(c.pair)
        out["exact"] = {"restitution": e, "contact_time": tc, "law": law.summary()}
        out["relative_error"] = {
            "restitution": c.restitution / e - 1.0 if e else math.nan,
            "contact_time": c.contact_time / tc - 1.0 if math.isfinite(tc) and tc else math.nan}
    return out


def collision_text(path: Path, coll: dict) -> str:
    """``analyze``'s lines for a collision scene."""
    if "reason" in coll:
        return f"{path}: a collision scene, but no binary collision to measure: {coll['reason']}"
    m = coll["measured"]
    who = "a disk and a wall disk" if m["with_wall"] else f"disks {m['ids'][0]} and {m['ids'][1]}"
    lines = [f"{path}: a collision scene; its first binary collision ({who}, m_eff = "
             f"{m['m_eff']:.4g} kg, t = {m['t_touch']:.5g} to {m['t_separate']:.5g} s):"]
    ex, rel = coll.get("exact"), coll.get("relative_error", {})
    for key, label, unit, scale in (("restitution", "restitution e", "", 1.0),
                                    ("contact_time", "contact time t_c", "ms", 1e3)):
        line = f"  {label:18s} {m[key] * scale:12.6g} {unit:3s}"
        if ex:
            line += (f"  exact law {ex[key] * scale:.6g} {unit}".rstrip()
                     + f"  ({rel[key]:+.3%})")
        lines.append(line)
    if m.get("gravity_share"):
        lines.append(f"  gravity changes the pair's speed by {m['gravity_share']:.2%} of the "
                     "impact speed during the contact, which the exact law leaves out")
    if ex:
        lines.append(f"  exact law: {ex['law']}")
    return "\n".join(lines)


def _clean(v):
    if isinstance(v, float):
        return v if math.isfinite(v) else None
    if isinstance(v, dict):
        return {k: _clean(x) for k, x in v.items()}
    return v


def _replicas(rundir: Path, names) -> dict:
    """The same point's runs in a sweep with seeds (RUNDIR's parent): per observable
    ``{"replica_std", "replica_mean", "replicas"}``, from the sweep's results table."""
    import tomllib
    import numpy as np
    from lammpsgran.sweep import RESULTS_CSV, SEED_KEY, SWEEP_FILE, read_table
    sweepdir = rundir.resolve().parent
    if not ((sweepdir / SWEEP_FILE).is_file() and (sweepdir / RESULTS_CSV).is_file()):
        return {}
    grid = list(tomllib.loads((sweepdir / SWEEP_FILE).read_text())["sweep"].get("grid", {}))
    rows = read_table(sweepdir)
    me = next((r for r in rows if r.get("run") == rundir.resolve().name), None)
    if me is None or SEED_KEY not in me:
        return {}
    same = [r for r in rows if r.get("status") == "ok" and all(r.get(k) == me.get(k)
                                                                 for k in grid)]
    out = {}
    for k in names:
        vals = np.array([r[k] for r in same if isinstance(r.get(k), (int, float))
                         and math.isfinite(r[k])], float)
        if len(vals) > 1:
            out[k] = {"replica_std": float(np.std(vals, ddof=1)),
                      "replica_mean": float(np.mean(vals)), "replicas": len(vals)}
    return out


def _evidence(rundir: Path, given, scene: dict):
    """The timestep evidence for this run: ``--evidence``, else a converge.json up to three
    levels above RUNDIR, else the packaged one -- the last two only when they measured the
    same flow (:func:`lammpsgran.timestep.evidence.converge.flow_identity`)."""
    from importlib.resources import files
    from lammpsgran.timestep.evidence.converge import EVIDENCE_FILE, flow_identity, load_evidence
    if given:
        return load_evidence(given), str(given)
    me = flow_identity(scene)
    for up in list(rundir.resolve().parents)[:3]:
        if (up / EVIDENCE_FILE).is_file():
            ev = load_evidence(up / EVIDENCE_FILE)
            if ev.get("identity") == me:
                return ev, str(up / EVIDENCE_FILE)
    packaged = files("lammpsgran") / "data" / "flow-dt.json"
    if packaged.is_file():
        ev = json.loads(packaged.read_text())
        if ev.get("identity") == me:
            return ev, "lammpsgran/data/flow-dt.json"
    return None, None


def error_budget(rundir: Path, summary: dict, evidence=None) -> dict:
    """Each observable's statistical error and, with evidence, the timestep's (module
    docstring)."""
    from lammpsgran.rundir.reader import Run
    from lammpsgran.timestep.evidence.converge import timestep_error
    names = [k for k in summary if f"{k}_err" in summary]
    run = Run(rundir)
    reps = _replicas(rundir, names)
    ev, source = _evidence(rundir, evidence, run.scene)
    dt = float(run.manifest.get("dt", 0.0))
    out = {}
    for k in names:
        e = {"block": summary[f"{k}_err"]}
        if k in reps:
            e.update(reps[k], statistical=reps[k]["replica_std"],
                     statistical_source=f"spread of {reps[k]['replicas']} replicas (seeds) "
                                        "of this sweep point")
        else:
            e.update(statistical=summary[f"{k}_err"], statistical_source="block averages "
                     "over time (they can understate the run-to-run spread: run replicas)")
        if ev is not None:
            ts = timestep_error(ev, k, dt)
            if ts is not None:
                e.update(timestep=ts["systematic"], timestep_rel=ts["systematic_rel"],
                         timestep_source=source)
        out[k] = e
    return out
