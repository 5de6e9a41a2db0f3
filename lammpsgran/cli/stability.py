"""``lammpsgran stability SCENE``: timestep sweep against the derived bound."""

from __future__ import annotations

import json
import math

from lammpsgran.cli.common import EXIT_INPUT, EXIT_OK, engine_arg, error, set_arg
from lammpsgran.scene import SceneError
from lammpsgran.timestep.evidence.stability import DEFAULT_CASES, DEFAULT_RANGE


def cmd(args) -> int:
    from lammpsgran.timestep.evidence.stability import StabilitySweep
    try:
        for flag, v in (("--dt-min", args.dt_min), ("--dt-max", args.dt_max),
                        ("--duration", args.duration)):
            if v is not None and (not math.isfinite(v) or v <= 0):
                raise SceneError(flag, v, "must be > 0 (seconds)")
        if args.dt_min is not None and args.dt_max is not None and args.dt_min >= args.dt_max:
            raise SceneError("--dt-min", args.dt_min, f"must be < --dt-max = {args.dt_max!r}")
        if args.cases < 2:
            raise SceneError("--cases", args.cases, "must be a whole number >= 2")
        sweep = StabilitySweep().compute(args.scene, engine=args.engine, dt_min=args.dt_min,
                                         dt_max=args.dt_max, n=args.cases,
                                         duration=args.duration, overrides=args.set,
                                         out=args.out)
    except SceneError as exc:
        error(f"stability: {exc}")
        return EXIT_INPUT
    if args.json:
        print(json.dumps(sweep.to_dict(), indent=2, default=float))
    else:
        print(sweep.table())
    return EXIT_OK


def register(subparsers) -> None:
    q = subparsers.add_parser(
        "stability", help="sweep the timestep: measured stability threshold vs the bounds",
        description="Run SCENE at a range of timesteps, classify each run (stable, inaccurate, "
                    "unstable), bisect the largest stable dt and compare it with the velocity "
                    "Verlet bound and the seed report's.")
    q.add_argument("scene", metavar="SCENE", help="built-in scene name or a .toml path")
    engine_arg(q, "the engine that runs every case")
    q.add_argument("--dt-min", type=float, default=None, metavar="X",
                   help=f"smallest dt [s] (default {DEFAULT_RANGE[0]:g} x the bound)")
    q.add_argument("--dt-max", type=float, default=None, metavar="Y",
                   help=f"largest dt [s] (default {DEFAULT_RANGE[1]:g} x the bound)")
    q.add_argument("--cases", type=int, default=DEFAULT_CASES, metavar="N",
                   help=f"timesteps in the sweep before bisection (default {DEFAULT_CASES})")
    q.add_argument("--duration", type=float, default=None, metavar="T",
                   help="simulated time per case [s] (default: the scene's)")
    set_arg(q)
    q.add_argument("--json", action="store_true", help="print the result as JSON")
    q.add_argument("--out", default=None, metavar="DIR",
                   help="keep each case's run directory under DIR (default: a temp dir)")
    q.set_defaults(func=cmd)
