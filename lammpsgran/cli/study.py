"""``lammpsgran study couette``: the Couette study of Howell & Behringer
(:mod:`lammpsgran.studies.couette_study`).

    lammpsgran study couette [--out DIR] [--fractions 0.79,0.8,0.81,0.82,0.825] [--omegas 1,3,10]
                             [--rate-fractions 0.79,0.82,0.8,0.81,0.825] [--seeds 3] [--turns 3]
                             [--extend 3]
                             [--mus "0.1=0.785:0.825:5;0.5=..."] [--scan-omega 3]
                             [--experiment-fractions 0.79,0.81,0.825,0.8,0.82] [--experiment-seeds 2]
                             [--duration S] [--workers N | --scheduler ADDR]
                             [--engine lammps|numpy] [--set KEY=VALUE ...] [--quick]
                             [--plan | --finished-only | --report-only]

Exit status 0 when the report is written; 2 for invalid options (the message names the flag,
the value and what is allowed); 1 when runs fail (their messages are printed).
"""

from __future__ import annotations

from lammpsgran.cli.common import (EXIT_ERROR, EXIT_INPUT, EXIT_OK, EXIT_SIGINT, EXIT_SIGTERM,
                                   engine_arg, error, set_arg)


def register(sub) -> None:
    """Add ``study`` to an argparse ``add_subparsers()`` object."""
    p = sub.add_parser("study", help="studies that sweep scenes and write a study report "
                                     "(couette: the jamming transition of a Couette cell)",
                       description="Run a study: many runs through the Dask sweep machinery, "
                                   "then one report.")
    kinds = p.add_subparsers(dest="study", required=True, metavar="STUDY",
                             help="the study to run: couette")
    c = kinds.add_parser(
        "couette", help="packing fraction x wheel speed in the built-in couette cell",
        description="Sweep the packing fraction across the jamming transition and the "
                    "wheel speed in the built-in couette cell (~1000 disks), each run from "
                    "a settled start to steady state; writes DIR/report.html with the "
                    "transition, the shear band, rate independence, force distributions, "
                    "G^2 and mu(r) (Howell, Behringer & Veje 1999; Kamrin & Koval 2012).")
    c.add_argument("--out", default="couette-study", metavar="DIR",
                   help="study directory (default: couette-study); re-running resumes it")
    c.add_argument("--fractions", default=None, metavar="START:STOP:COUNT",
                   help="packing fractions at the seed's friction (mu = 0.28) and the "
                        "friction scan's wheel speed, START:STOP:COUNT or a comma list "
                        "(default 0.79,0.8,0.81,0.82,0.825; --quick: 0.76,0.8)")
    c.add_argument("--omegas", default=None, metavar="A,B,C",
                   help="wheel speeds [rad/s] at mu = 0.28 (default 1,3,10: a decade)")
    c.add_argument("--rate-fractions", default=None, metavar="PHIS",
                   help="packing fractions of the wheel speeds other than --scan-omega "
                        "(default 0.79,0.82,0.8,0.81,0.825: --fractions, 0.79 and 0.82 "
                        "first; 'all': --fractions in its order)")
    c.add_argument("--seeds", type=int, default=None, metavar="N",
                   help="replicas (independent packings) per point (default 3)")
    c.add_argument("--turns", type=float, default=None, metavar="T",
                   help="wheel turns per run (default 3: Omega t_end = 6 pi)")
    c.add_argument("--extend", type=int, default=None, metavar="N",
                   help="a run not steady is continued from its last checkpoint by its own "
                        "length, up to N times (default 3: 3 turns, then 6, 9, 12; "
                        "--quick: 0)")
    c.add_argument("--mus", default=None, metavar="SCAN",
                   help="the friction scan: MU=FRACTIONS items separated by ';' "
                        "(default 0.1=0.785:0.825:5;0.5=0.78:0.82:5;0.8=0.77:0.81:5;"
                        "1=0.77:0.81:5), a comma list of frictions, or none")
    c.add_argument("--scan-omega", type=float, default=None, metavar="W",
                   help="the friction scan's wheel speed [rad/s] (default the middle of "
                        "--omegas)")
    c.add_argument("--experiment-fractions", default=None, metavar="PHIS",
                   help="packing fractions of the experiment's cell (couette-howell; "
                        "default 0.79,0.81,0.825,0.8,0.82), or none")
    c.add_argument("--experiment-seeds", type=int, default=None, metavar="N",
                   help="replicas per experiment-cell point (default 2)")
    c.add_argument("--duration", type=float, default=None, metavar="S",
                   help="seconds of shear per run instead of --turns (--quick: 0.2)")
    c.add_argument("--workers", type=int, default=None, metavar="N",
                   help="local Dask worker processes (default: one per core)")
    c.add_argument("--scheduler", default=None, metavar="ADDR",
                   help="address of a running Dask scheduler (tcp://host:8786): runs go to "
                        "its workers, on as many machines as it has")
    engine_arg(c, "the engine of every run")
    set_arg(c, "an override for every run")
    c.add_argument("--quick", action="store_true",
                   help="a small, short study (2 fractions x 2 speeds, ~300 disks, 0.3 s)")
    c.add_argument("--quiet", action="store_true", help="no progress bar and no log lines")
    c.add_argument("--plan", action="store_true",
                   help="print the study's groups, runs and their order; run nothing")
    c.add_argument("--finished-only", action="store_true",
                   help="run nothing: analyse the runs finished so far (a stopped study) "
                        "and write the report; the page lists every point not done")
    c.add_argument("--report-only", action="store_true",
                   help="only rewrite DIR/report.html and its figures from DIR/study.json")
    c.set_defaults(func=cmd)


def cmd(args) -> int:
    from lammpsgran.analysis import AnalysisInputError
    from lammpsgran.studies.couette_study import define, run_study
    if args.report_only:
        from lammpsgran.report.couette_study_report import rewrite_report
        print(f"study couette: {rewrite_report(args.out)}")
        return EXIT_OK
    if args.workers is not None and args.workers < 1:
        error(f"study couette: --workers = {args.workers}: must be a whole number >= 1")
        return EXIT_INPUT
    if args.workers is not None and args.scheduler:
        error("study couette: --workers and --scheduler: give one (the scheduler has its "
              "own workers)")
        return EXIT_INPUT
    try:
        spec = define(args.fractions, args.omegas, args.duration, set=args.set,
                      engine=args.engine, quick=args.quick, seeds=args.seeds,
                      turns=args.turns, mus=args.mus, scan_omega=args.scan_omega,
                      experiment=args.experiment_fractions,
                      rate_fractions=args.rate_fractions,
                      experiment_seeds=args.experiment_seeds, extend=args.extend)
    except AnalysisInputError as exc:
        error(f"study couette: {exc.name} = {exc.value!r}: {exc.allowed}")
        return EXIT_INPUT
    if args.plan:
        from lammpsgran.studies.couette_study import describe_plan
        print(describe_plan(spec))
        return EXIT_OK
    from lammpsgran.sweep import SweepError, SweepInterrupted
    try:
        from lammpsgran.report.couette_study_report import write_report
        run_study(args.out, spec, workers=args.workers, scheduler=args.scheduler,
                  write_page=write_report,
                  progress=not args.quiet, log=(lambda *a, **k: None) if args.quiet else print,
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
