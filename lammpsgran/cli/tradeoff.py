"""``lammpsgran tradeoff SCENE``: error against cost for each law, engine, integrator and dt
(:mod:`lammpsgran.timestep.evidence.tradeoff`); with ``--from-converge PATH`` a sustained flow's
observables against their statistical floor, from converge evidence, nothing run
(:mod:`lammpsgran.timestep.evidence.tradeoff_flow`).  Exit 2 for bad input, naming the option."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from lammpsgran.cli.common import EXIT_INPUT, error, set_arg
from lammpsgran import integrators as registry
from lammpsgran.timestep.evidence.tradeoff import (DENSE_SCENE, ENGINES, FRACTIONS, LAWS,
                                         Point, chart, sweep, winners, winners_markdown,
                                         write_csv)


def _list(text: str, allowed, flag: str):
    items = list(allowed) if text == "all" else [x.strip() for x in text.split(",") if x.strip()]
    for x in items:
        if x not in allowed:
            error(f"{flag}: {x!r} is not allowed; allowed: {', '.join(allowed)} (or 'all')")
            return None
    return items


#: the sweep's options and their defaults (None in the parser, so --from-converge can tell
#: an option given from one left alone)
SWEEP_DEFAULTS = {"laws": ",".join(LAWS), "engines": ",".join(ENGINES),
                  "integrators": registry.DEFAULT, "points": len(FRACTIONS),
                  "finest": 1.0 / FRACTIONS[0], "set": None, "keep": None}


def cmd(args) -> int:
    if args.from_converge:
        return cmd_from_converge(args)
    for k, v in SWEEP_DEFAULTS.items():
        if getattr(args, k) is None and v is not None:
            setattr(args, k, v)
    if args.json:
        error("--json: only with --from-converge (the sweep writes tradeoff.csv)")
        return EXIT_INPUT
    laws = _list(args.laws, LAWS, "--laws")
    engines = _list(args.engines, ENGINES, "--engines")
    integrators = _list(args.integrators, registry.names(), "--integrators")
    if laws is None or engines is None or integrators is None:
        return EXIT_INPUT
    if args.points < 2:
        error(f"--points = {args.points}: must be >= 2")
        return EXIT_INPUT
    if not 6.0 < args.finest <= 1e5:
        error(f"--finest = {args.finest}: must be in (6, 100000] (steps per contact time)")
        return EXIT_INPUT
    fracs = tuple(np.geomspace(1.0 / args.finest, FRACTIONS[-1], args.points))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    def show(p: Point):
        print(f"  {p.law:15s} {p.method:28s} dt={p.dt:.3g} s ({p.dt_over_unit:.4f} t_c) "
              f"error={p.error:.3g}  cost={p.wall_per_sim_s:.3g} s/s  "
              f"{p.ns_per_atom_step:.0f} ns/atom-step", flush=True)

    points = sweep(args.scene, laws=laws, engines=engines, fractions=fracs, overrides=args.set,
                   workdir=out / "runs" if args.keep else None,
                   progress=None if args.quiet else show,
                   integrators=integrators)
    write_csv(points, out / "tradeoff.csv")
    chart(points, out / "tradeoff.png", f"{args.scene}: error against cost")
    table = winners_markdown(winners(points))
    (out / "winners.md").write_text(f"# {args.scene}: the cheapest method at each accuracy\n\n"
                                    + table)
    print("cheapest method at each accuracy (cost of the others relative to it):")
    print(table)
    print(f"wrote {out / 'tradeoff.csv'}, {out / 'tradeoff.png'} and {out / 'winners.md'}")
    return 0


def cmd_from_converge(args) -> int:
    """The flow trade-off from converge evidence (:mod:`lammpsgran.timestep.evidence.tradeoff_flow`)."""
    import json
    import math
    from lammpsgran.timestep.evidence.tradeoff_flow import from_converge
    given = [k for k in SWEEP_DEFAULTS if getattr(args, k) not in (None, [], False)]
    if given:
        flags = ", ".join("--" + k for k in given)
        error(f"{flags} = {', '.join(repr(getattr(args, k)) for k in given)}: not used with "
              "--from-converge (the evidence fixes the engine, integrator, law and dts); "
              "allowed with it: --out, --json, --quiet")
        return EXIT_INPUT
    from lammpsgran.scene import load_scene
    res = from_converge(args.from_converge, args.out, scene=load_scene(args.scene).name)
    if args.json:
        def clean(v):
            return v if not isinstance(v, float) or math.isfinite(v) else None
        print(json.dumps({"winners": [{k: clean(v) for k, v in r.items()}
                                      for r in res["winners"]],
                          "measured": res["measured"], "not_measured": res["not_measured"],
                          "files": res["files"]}, indent=1))
        return 0
    if not args.quiet:
        print("the cheapest dt whose timestep error is below the statistical floor:")
        print(res["table"])
    print("wrote " + ", ".join(res["files"]))
    return 0


def register(subparsers) -> None:
    q = subparsers.add_parser("tradeoff",
                              help="error against cost for each law, engine, integrator and dt")
    q.add_argument("scene", metavar="SCENE",
                   help=f"scene name or .toml path, or {DENSE_SCENE!r} (a ~150-disk sheared "
                        "annulus)")
    q.add_argument("--from-converge", action="append", metavar="PATH",
                   help="draw a sustained flow's trade-off from `lammpsgran converge` evidence "
                        "instead of running (a converge.json or its directory; repeat for "
                        "another engine/integrator of the same flow): each observable's "
                        "timestep error against cost with the statistical floor, and "
                        "winners.md/.csv, the cheapest dt below the floor")
    q.add_argument("--laws", help="comma list or 'all' (default: every registered law)")
    q.add_argument("--engines", help="comma list (default: both)")
    q.add_argument("--integrators",
                   help="integrators, comma list or 'all' (default: "
                        f"{registry.DEFAULT}; each engine runs those it can, LAMMPS velocity "
                        "Verlet only): " + ", ".join(registry.names()))
    q.add_argument("--points", type=int,
                   help="timesteps per curve, from t_c/FINEST to t_c/6")
    q.add_argument("--finest", type=float, metavar="FINEST",
                   help=f"the smallest dt is t_c/FINEST (default {1 / FRACTIONS[0]:g})")
    set_arg(q, "override a key of every case's scene")
    q.add_argument("--out", default="tradeoff-out", metavar="DIR",
                   help="directory of tradeoff.csv, tradeoff.png and winners.md (and, with "
                        "--from-converge, winners.csv) (default tradeoff-out)")
    q.add_argument("--json", action="store_true",
                   help="with --from-converge: print the winners as JSON")
    q.add_argument("--quiet", action="store_true",
                   help="no line per case (the table of winners is still printed; with "
                        "--from-converge: only the files written)")
    q.add_argument("--keep", action="store_true", default=None,
                   help="keep every run directory under OUT/runs")
    q.set_defaults(func=cmd)
