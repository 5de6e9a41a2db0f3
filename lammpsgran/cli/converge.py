"""``lammpsgran converge SCENE``: a timestep ladder with replicas, the systematic error of
each observable against its statistical error, and the dt minimising their sum at a
wall-time budget (:mod:`lammpsgran.timestep.evidence.converge`).

Exit status: 0 done; 2 invalid input (a bad option, observable or scene key), before
anything runs; 1 runs failed so that fewer than two timesteps are usable, or interrupted
(re-run the same command to resume).
"""

from __future__ import annotations

import json
import shlex
import sys
from pathlib import Path

from lammpsgran.cli.common import (EXIT_ERROR, EXIT_INPUT, EXIT_OK, EXIT_SIGINT, EXIT_SIGTERM,
                                   check_ranks, engine_arg, error, np_arg, set_arg)


def _floats(flag):
    import argparse

    def conv(text):
        try:
            return [float(x) for x in text.split(",") if x.strip()]
        except ValueError:
            raise argparse.ArgumentTypeError(f"{flag} = {text!r}: must be numbers separated "
                                             "by commas, e.g. 4e-6,1.6e-5,6.4e-5") from None
    return conv


def register(sub) -> None:
    from lammpsgran.cli.sweep import _positive_int
    from lammpsgran.timestep.evidence.converge import DEFAULT_BUDGET
    q = sub.add_parser(
        "converge", help="a dt ladder with replicas: each observable's timestep error "
                         "against its statistical error, and the dt that minimises the total "
                         "at a wall-time budget",
        description="Runs SCENE at the per-collision dt and at fractions of the stiffest "
                    "pair's stability bound, each with --replicas packings, as one resumable "
                    "sweep (OUT/ladder); writes OUT/converge.json (the recommended dt and its "
                    "evidence) and OUT/converge.png.")
    q.add_argument("scene", metavar="SCENE", help="built-in scene name or a .toml path")
    q.add_argument("--observables", default="", metavar="A,B,...",
                   help="summary observables to judge (default: every one `analyze` reports)")
    q.add_argument("--budget", type=float, default=DEFAULT_BUDGET, metavar="SECONDS",
                   help=f"wall time spent on the measurement (default {DEFAULT_BUDGET:g} s)")
    q.add_argument("--replicas", type=_positive_int("--replicas"), default=4, metavar="N",
                   help="independent packings per dt (>= 2; default 4)")
    q.add_argument("--dts", type=_floats("--dts"), default=None, metavar="DT,DT,...",
                   help="the ladder [s] (default: the collision dt and 1/32..1/2 of the "
                        "stability bound)")
    set_arg(q)
    q.add_argument("--out", help="output directory (default: converge/SCENE)")
    engine_arg(q, "the engine of every run")
    np_arg(q, "1 rank per run (the workers fill the cores)")
    q.add_argument("--workers", type=_positive_int("--workers"), metavar="N",
                   help="local Dask worker processes (default: the cores over --np)")
    q.add_argument("--scheduler", metavar="ADDRESS", help="a running Dask scheduler")
    q.add_argument("--force", action="store_true",
                   help="replace a different ladder's definition in OUT/ladder")
    q.add_argument("--json", action="store_true", help="print the evidence as JSON")
    q.add_argument("--quiet", action="store_true", help="no progress bar")
    q.set_defaults(func=cmd)


def cmd(args) -> int:
    from lammpsgran.scene import SceneError
    from lammpsgran.timestep.evidence.converge import EVIDENCE_FILE, CHART_FILE, _clean, converge, table
    from lammpsgran.sweep import SweepError, SweepInterrupted
    out = Path(args.out or f"converge/{Path(args.scene).stem}")
    obs = [o.strip() for o in args.observables.split(",") if o.strip()] or None
    log = (lambda line: print(line, file=sys.stderr)) if args.json else print
    # the one --np parser; the workers fill the cores, so auto is 1 rank per run
    args.np = 1 if args.np == "auto" else args.np
    try:
        check_ranks(args.np, args.oversubscribe)
        res = converge(args.scene, obs, args.budget, out, set=args.set,
                       replicas=args.replicas, dts=args.dts, engine=args.engine, np=args.np,
                       workers=args.workers, scheduler=args.scheduler, force=args.force,
                       progress=not args.quiet, log=log,
                       command="lammpsgran " + " ".join(shlex.quote(a) for a in sys.argv[1:]))
    except SceneError as exc:
        error(f"invalid scene: {exc}")
        return EXIT_INPUT
    except SweepInterrupted as exc:       # Ctrl-C or SIGTERM: 130/143, as run and sweep
        error(str(exc))
        return EXIT_SIGTERM if exc.signal == "SIGTERM" else EXIT_SIGINT
    except SweepError as exc:
        error(str(exc))
        return EXIT_ERROR if exc.key == "ladder" else EXIT_INPUT
    if args.json:
        print(json.dumps(_clean(res), indent=1))
    else:
        print(table(res))
        print(f"wrote {out / EVIDENCE_FILE} and {out / CHART_FILE}")
    return EXIT_OK
