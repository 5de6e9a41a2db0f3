"""``lammpsgran tradeoff SCENE``: error against cost for each law, engine and dt."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from lammpsgran.cli.common import EXIT_INPUT, error
from lammpsgran.studies.tradeoff import ENGINES, FRACTIONS, LAWS, Point, chart, sweep, write_csv


def cmd(args) -> int:
    laws = [l.strip() for l in args.laws.split(",")]
    engines = [e.strip() for e in args.engines.split(",")]
    for l in laws:
        if l not in LAWS:
            error(f"--laws: {l!r} is not a contact law; allowed: {', '.join(LAWS)}")
            return EXIT_INPUT
    for e in engines:
        if e not in ENGINES:
            error(f"--engines: {e!r} is not an engine; allowed: {', '.join(ENGINES)}")
            return EXIT_INPUT
    if args.points < 2:
        error(f"--points = {args.points}: must be >= 2")
        return EXIT_INPUT
    fracs = tuple(np.geomspace(FRACTIONS[0], FRACTIONS[-1], args.points))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    def show(p: Point):
        print(f"  {p.law:15s} {p.engine:7s} dt={p.dt:.3g} s ({p.dt_over_unit:.4f} t_c) "
              f"error={p.error:.3g}  cost={p.wall_per_sim_s:.3g} s/s  "
              f"{p.ns_per_atom_step:.0f} ns/atom-step")

    points = sweep(args.scene, laws=laws, engines=engines, fractions=fracs, overrides=args.set,
                   workdir=out / "runs" if args.keep else None, progress=show)
    write_csv(points, out / "tradeoff.csv")
    chart(points, out / "tradeoff.png", f"{args.scene}: error against cost")
    print(f"wrote {out / 'tradeoff.csv'} and {out / 'tradeoff.png'}")
    return 0


def register(subparsers) -> None:
    q = subparsers.add_parser("tradeoff", help="error against cost for each law, engine and dt")
    q.add_argument("scene", metavar="SCENE")
    q.add_argument("--laws", default=",".join(LAWS), help="comma list (default: all four)")
    q.add_argument("--engines", default=",".join(ENGINES), help="comma list (default: both)")
    q.add_argument("--points", type=int, default=len(FRACTIONS),
                   help="timesteps per curve, from t_c/200 to t_c/6")
    q.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    q.add_argument("--out", default="tradeoff-out")
    q.add_argument("--keep", action="store_true", help="keep every run directory under OUT/runs")
    q.set_defaults(func=cmd)
