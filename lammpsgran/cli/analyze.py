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
(:func:`lammpsgran.verify.budget.error_budget`) and ``timestep_source``.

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
    from lammpsgran.analysis import AnalysisInputError
    from lammpsgran.analysis.collision import collision_summary
    from lammpsgran.analysis.summary import OBSERVABLES, summarize
    from lammpsgran.verify.budget import error_budget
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
