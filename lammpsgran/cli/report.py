"""``lammpsgran report``: the HTML report of run directories, or the comparison page."""

from __future__ import annotations

from pathlib import Path

from lammpsgran.cli.common import EXIT_INPUT, EXIT_OK, error, set_arg


def cmd(args) -> int:
    if len(args.rundirs) == 1 and not args.compare:
        from lammpsgran.report.sweep_report import is_sweep_dir, sweep_report
        if is_sweep_dir(args.rundirs[0]):
            print(f"report: {sweep_report(args.rundirs[0], args.out)}")
            return EXIT_OK
    if args.compare:
        if args.rundirs:
            error("report: give RUNDIR... or --compare SCENE, not both")
            return EXIT_INPUT
        from lammpsgran.cli.compare import unexercised_exit
        from lammpsgran.report.comparison_report import comparison_page
        path, res = comparison_page(args.compare, Path(args.out or "comparison/report.html"),
                                    steps=args.steps, overrides=args.set,
                                    stability_cases=args.cases, tradeoff_points=args.points)
        print(f"report: {path}")
        return unexercised_exit(res, args.allow_unexercised)
    if not args.rundirs:
        error("report: give one or more RUNDIRs, or --compare SCENE")
        return EXIT_INPUT
    from lammpsgran.report.run_report import write_report
    path = write_report([Path(d) for d in args.rundirs], Path(args.out) if args.out else None,
                        progress=not args.quiet, inversion=args.inversion)
    print(f"report: {path}")
    return EXIT_OK


def register(sub) -> None:
    q = sub.add_parser("report", help="HTML report of run directories, or the comparison view "
                                      "of a scene (--compare)")
    q.add_argument("rundirs", nargs="*", metavar="RUNDIR",
                   help="run directories (several: one page comparing them), or a sweep directory")
    q.add_argument("--out", metavar="FILE", help="report file (default: RUNDIR/report.html for one run; "
                                 "required for several, which it writes into none of; "
                                 "comparison/report.html with --compare)")
    q.add_argument("--compare", metavar="SCENE", help="LAMMPS vs NumPy vs analytic for SCENE, "
                   "with the stability sweep and the trade-off chart, on one page")
    q.add_argument("--steps", type=int, help="--compare: steps of the engine comparison "
                   "(default: the window the scene calls for)")
    q.add_argument("--cases", type=int, default=8, help="--compare: stability cases per engine")
    q.add_argument("--points", type=int, default=4, help="--compare: trade-off dts per engine")
    q.add_argument("--quiet", action="store_true", help="no progress bar while reading frames")
    q.add_argument("--inversion", action="store_true", help="also invert the last frame's "
                   "photoelastic image and show the fitted force network beside the true one "
                   "(off by default: it costs seconds to minutes)")
    from lammpsgran.cli.compare import allow_arg
    allow_arg(q)
    set_arg(q)
    q.set_defaults(func=cmd)
