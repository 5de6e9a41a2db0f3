"""``lammpsgran demo``: the embedded default scene end to end, with its report.  It runs as
``lammpsgran run couette`` would: ``--np auto`` by default (the same rank choice, printed and
kept in the manifest), the same warnings."""

from __future__ import annotations

from pathlib import Path

from lammpsgran.cli.common import EXIT_INPUT, check_ranks, error, np_arg, set_arg, status_exit


DEMO_SCENE = "couette"


def cmd(args) -> int:
    from lammpsgran.cli.run import announce_ranks, engine_check, warn_plan
    from lammpsgran.engines import DEFAULT_ENGINE
    from lammpsgran.engines.orchestrator import run_scene
    from lammpsgran.report.run_report import write_report
    problem = engine_check(DEFAULT_ENGINE, args.np)
    if problem:
        error(problem)
        return EXIT_INPUT
    check_ranks(args.np, args.oversubscribe)
    out = Path(args.out)
    print(f"lammpsgran demo: the built-in '{DEMO_SCENE}' scene in LAMMPS -> {out}")

    def on_plan(plan):
        warn_plan(plan)
        announce_ranks(plan, DEFAULT_ENGINE, args.np)
    manifest = run_scene(DEMO_SCENE, out, nprocs=args.np, overrides=args.set,
                         progress=not args.quiet, on_plan=on_plan)
    code = status_exit(manifest, out)
    path = write_report([out], None)
    print(f"report: {path}")
    return code


def register(sub) -> None:
    from lammpsgran.cli.run import NP_AUTO_HELP
    q = sub.add_parser("demo", help="run the embedded default scene end to end, with a report")
    q.add_argument("--out", metavar="DIR", default="demo-out", help="run directory (default: demo-out)")
    set_arg(q)
    np_arg(q, NP_AUTO_HELP)
    q.add_argument("--quiet", action="store_true", help="no progress bar")
    q.set_defaults(func=cmd)
