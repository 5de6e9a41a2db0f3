"""``lammpsgran study couette``: the Couette study of Howell & Behringer
(:mod:`lammpsgran.studies.couette`).

Its design options are the study's declared options
(:data:`lammpsgran.studies.couette.design.OPTIONS`: one flag each, its help and default
from the declaration); the run options
(``--out``, ``--workers``, ``--scheduler``, ``--engine``, ``--set``, ``--quick``, ...) are the
command's own.  Exit status 0 when the results (and page) are written; 2 for invalid options
(the message names the flag, the value and what is allowed), before anything runs; 1 when
runs fail (their messages are printed); 130/143 when stopped by Ctrl-C/SIGTERM.
"""

from __future__ import annotations

from lammpsgran.cli.common import (EXIT_ERROR, EXIT_INPUT, EXIT_OK, EXIT_SIGINT, EXIT_SIGTERM,
                                   engine_arg, error, set_arg)


def _shown(value) -> str:
    if isinstance(value, dict):
        return ";".join(f"{k:g}=" + ",".join(f"{x:g}" for x in v) if v else f"{k:g}"
                        for k, v in value.items()) or "none"
    if isinstance(value, (list, tuple)):
        return ",".join(f"{x:g}" for x in value) or "none"
    if value == "":
        return "none"
    return f"{value:g}" if isinstance(value, float) else str(value)


def register(sub) -> None:
    """Add ``study`` to an argparse ``add_subparsers()`` object."""
    from lammpsgran.studies.couette.design import OPTIONS
    p = sub.add_parser("study", help="studies that sweep scenes and write a study report "
                                     "(couette: the jamming transition of a Couette cell)",
                       description="Run a study: many runs through the Dask sweep machinery, "
                                   "then its results and one page.")
    kinds = p.add_subparsers(dest="study", required=True, metavar="STUDY",
                             help="the study to run: couette")
    c = kinds.add_parser(
        "couette", help="packing fraction x wheel speed x friction in a Couette cell",
        description="The jamming transition of a sheared 2D Couette cell (Howell, Behringer "
                    "& Veje 1999) against the grains' friction and the wheel speed, with the "
                    "walls' grip held fixed: each run from a settled start to a steady state "
                    "(kinetic energy, pressure and coordination), the transition by one "
                    "criterion (P / k_n = 1e-4) with replica intervals, the rate exponents "
                    "and regimes; writes DIR/study.json and DIR/report.html.")
    c.add_argument("--out", default="couette-study", metavar="DIR",
                   help="study directory (default: couette-study); re-running resumes it")
    for opt in OPTIONS:
        if not opt.cli:
            continue
        quick = f"; --quick: {_shown(opt.quick)}" if opt.has_quick else ""
        default = "none" if opt.default is None else _shown(opt.default)
        c.add_argument(opt.option, dest=opt.name, default=None, metavar=opt.metavar or None,
                       help=f"{opt.help} (default {default}{quick})")
    c.add_argument("--workers", type=int, default=None, metavar="N",
                   help="local Dask worker processes (default: one per core)")
    c.add_argument("--scheduler", default=None, metavar="ADDR",
                   help="address of a running Dask scheduler (tcp://host:8786): runs go to "
                        "its workers, on as many machines as it has")
    engine_arg(c, "the engine of every run")
    set_arg(c, "an override for every run")
    c.add_argument("--quick", action="store_true",
                   help="a small, short design (~270 disks, 0.2 s runs, 11 runs in all): "
                        "every part of the page in a minute")
    c.add_argument("--quiet", action="store_true", help="no progress bar and no log lines")
    c.add_argument("--plan", action="store_true",
                   help="print the study's groups, runs and their order; run nothing")
    c.add_argument("--finished-only", action="store_true",
                   help="run nothing: analyse the runs finished so far (a stopped study) "
                        "and write the results and page, which list every run not done")
    c.add_argument("--report-only", action="store_true",
                   help="run and analyse nothing: compute the results again from "
                        "DIR/study.json's analyses and rewrite it, the page and its figures")
    c.set_defaults(func=cmd)


def cmd(args) -> int:
    from lammpsgran.errors import InputError
    from lammpsgran.studies.couette.design import OPTION, OPTIONS, define, describe_plan
    if args.report_only:
        from lammpsgran.plotting import write_json
        from lammpsgran.report.couette_study_report import write_report
        from lammpsgran.studies.couette import results
        try:
            note = None if args.note is None else OPTION["note"].value(args.note)
            res = results.recompute(args.out, note=note)
        except (FileNotFoundError, InputError) as exc:
            error(f"study couette: {exc}")
            return EXIT_INPUT
        write_json(f"{args.out}/study.json", res)
        print(f"study couette: {write_report(res, args.out)}")
        return EXIT_OK
    if args.workers is not None and args.workers < 1:
        error(f"study couette: --workers = {args.workers}: must be a whole number >= 1")
        return EXIT_INPUT
    if args.workers is not None and args.scheduler:
        error("study couette: --workers and --scheduler: give one (the scheduler has its "
              "own workers)")
        return EXIT_INPUT
    given = {o.name: getattr(args, o.name) for o in OPTIONS if o.cli}
    try:
        spec = define(quick=args.quick, engine=args.engine, set=args.set, **given)
    except InputError as exc:
        error(f"study couette: {exc}")
        return EXIT_INPUT
    if args.plan:
        print(describe_plan(spec))
        return EXIT_OK
    from lammpsgran.report.couette_study_report import write_report
    from lammpsgran.studies.couette.runs import run_study
    from lammpsgran.sweep import SweepError, SweepInterrupted
    try:
        run_study(args.out, spec, workers=args.workers, scheduler=args.scheduler,
                  write_page=write_report, progress=not args.quiet,
                  log=(lambda *a, **k: None) if args.quiet else print,
                  finished_only=args.finished_only)
    except SweepInterrupted as exc:
        error(f"study couette: {exc}")
        return EXIT_SIGTERM if exc.signal == "SIGTERM" else EXIT_SIGINT
    except SweepError as exc:
        error(f"study couette: {exc}")
        return EXIT_INPUT
    except RuntimeError as exc:
        error(str(exc))
        return EXIT_ERROR
    return EXIT_OK
