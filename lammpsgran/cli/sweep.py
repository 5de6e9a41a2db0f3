"""``lammpsgran sweep``: the sweep subcommand (registered by the main CLI's PLUGINS list).

Exit status: 0 every run ok; 3 some unstable (none failed); 1 some failed; 130 / 143
stopped by SIGINT (Ctrl-C) / SIGTERM, as ``run``; 2 invalid input (a bad grid or option, or a point that is not a valid scene: the message names
the point and the key), before anything runs.
"""

from __future__ import annotations

import sys
from pathlib import Path

from lammpsgran.cli.common import (EXIT_INPUT, EXIT_SIGINT, EXIT_SIGTERM,
                                   check_ranks, engine_arg, error, np_arg, set_arg)


def _positive_int(flag):
    import argparse

    def conv(text):
        try:
            n = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{flag} = {text!r}: must be a whole number >= 1"
                                             ) from None
        if n < 1:
            raise argparse.ArgumentTypeError(f"{flag} = {n}: must be a whole number >= 1")
        return n
    return conv


def _nonnegative_int(text):
    import argparse
    try:
        n = int(text)
    except ValueError:
        n = -1
    if n < 0:
        raise argparse.ArgumentTypeError(f"--retries = {text!r}: must be a whole number >= 0")
    return n


def register(sub):
    """Add ``sweep`` to an argparse ``add_subparsers()`` object."""
    from lammpsgran.sweep import CLUSTERS, DEFAULT_RETRIES
    q = sub.add_parser(
        "sweep", help="run a scene over a grid of keys and seeds on Dask workers, into one "
                      "directory with a results table",
        description="One run directory per point, a sweep.toml, results.csv (+ Parquet "
                    "with pyarrow) and results-mean.csv (seeds averaged). Re-running the same "
                    "command continues it: finished runs are "
                    "kept untouched, interrupted or killed ones resume from their newest "
                    "checkpoint (from step 0 without one), new or failed ones run.")
    q.add_argument("scene", metavar="SCENE", help="built-in scene name or a .toml path")
    q.add_argument("--grid", action="append", default=[], metavar="KEY=VALUES",
                   help="a swept key: a list 0.76,0.78 or a range START:STOP:COUNT "
                        "(0.74:0.82:9); several --grid keys form a product (repeatable)")
    q.add_argument("--zip", action="store_true", help="pair the --grid keys' values "
                   "(equal lengths) instead of taking their product")
    q.add_argument("--seeds", type=_positive_int("--seeds"), default=1, metavar="N",
                   help="repeat every point with N packing seeds (particles.seed = the "
                        "scene's seed + 0..N-1)")
    set_arg(q, "fix a scene key for every point, as in `run`")
    q.add_argument("--out", metavar="DIR", help="sweep directory (default: sweeps/SCENE)")
    engine_arg(q, "the engine of every run")
    np_arg(q, "1 rank per run (the workers fill the cores)")
    q.add_argument("--force", action="store_true", help="replace the definition of a "
                   "different sweep in --out (runs whose scene is unchanged are kept)")
    q.add_argument("--retries", type=_nonnegative_int, default=DEFAULT_RETRIES, metavar="N",
                   help=f"re-runs of a run whose worker died (default {DEFAULT_RETRIES})")
    q.add_argument("--quiet", action="store_true", help="no progress bar")
    where = q.add_argument_group("where the runs go (default: a LocalCluster)")
    where.add_argument("--workers", type=_positive_int("--workers"), metavar="N",
                       help="local worker processes (default: the cores over --np); with "
                            "--cluster: the number of jobs when --jobs is not given")
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="connect to a running Dask scheduler, e.g. tcp://10.0.0.5:8786")
    where.add_argument("--cluster", choices=CLUSTERS, help="submit workers as batch jobs "
                       "with dask-jobqueue (pip install 'lammpsgran[cluster]')")
    jq = q.add_argument_group("--cluster options (dask-jobqueue)")
    jq.add_argument("--jobs", type=_positive_int("--jobs"), metavar="N",
                    help="batch jobs to submit (default 1)")
    jq.add_argument("--workers-per-job", type=_positive_int("--workers-per-job"), default=1,
                    metavar="N", help="single-threaded workers in each job; the job asks "
                                      "for N x --np cores (default 1)")
    jq.add_argument("--queue", help="queue / partition (-p, -q)")
    jq.add_argument("--account", help="account or project to charge (-A; LSF -P)")
    jq.add_argument("--walltime", help="job time limit, e.g. 02:00:00 (LSF: 02:00)")
    jq.add_argument("--memory", default="4GB", help="memory per job (default 4GB)")
    jq.add_argument("--prologue", action="append", default=[], metavar="LINE",
                    help="a shell line run before the worker starts, e.g. "
                         "'source ~/venv/bin/activate' (repeatable)")
    jq.add_argument("--directive", action="append", default=[], metavar="TEXT",
                    help="an extra scheduler directive, e.g. '--constraint=skylake' "
                         "(repeatable)")
    jq.add_argument("--interface", help="network interface the workers use, e.g. ib0")
    jq.add_argument("--local-directory", help="node-local scratch for the workers, "
                                              "e.g. $TMPDIR")
    jq.add_argument("--job-script", action="store_true", help="print the job script that "
                    "would be submitted, and exit (nothing is submitted or run)")
    q.set_defaults(func=sweep_main)
    return sub


_err = error


def cluster_options(args) -> dict:
    return {"jobs": args.jobs or args.workers or 1, "workers_per_job": args.workers_per_job,
            "queue": args.queue, "account": args.account, "walltime": args.walltime,
            "memory": args.memory, "prologue": args.prologue, "directives": args.directive,
            "interface": args.interface, "local_directory": args.local_directory}


def sweep_main(args) -> int:
    from lammpsgran.scene import SceneError
    from lammpsgran.sweep.clusters import jobqueue_cluster
    from lammpsgran.sweep import SweepError, SweepInterrupted, define, exit_status, sweep
    # the one --np parser; in a sweep the parallelism is the workers', so auto is 1 per run
    args.np = 1 if args.np == "auto" else args.np
    if not (args.cluster or args.scheduler or args.job_script):   # ranks on this machine
        check_ranks(args.np, args.oversubscribe)
    if args.job_script:
        if not args.cluster:
            error("--job-script = True: needs --cluster slurm|pbs|lsf")
            return EXIT_INPUT
        opts = cluster_options(args)
        opts.pop("jobs")
        try:
            define(args.scene, args.grid, set=args.set, zip=args.zip, seeds=args.seeds,
                   engine=args.engine, np=args.np)
            c = jobqueue_cluster(args.cluster, np=args.np, retries=args.retries, **opts)
        except (SweepError, SceneError) as exc:
            error(str(exc))
            return EXIT_INPUT
        try:
            print(c.job_script())
        finally:
            c.close()
        return 0
    if args.scheduler and args.cluster:
        error(f"--scheduler = {args.scheduler!r}: give --scheduler or --cluster, not both")
        return EXIT_INPUT
    out = Path(args.out or f"sweeps/{Path(args.scene).stem}")
    try:
        rows = sweep(args.scene, args.grid, out, set=args.set, zip=args.zip,
                     seeds=args.seeds, engine=args.engine, np=args.np, workers=args.workers,
                     scheduler=args.scheduler, cluster=args.cluster,
                     cluster_options=cluster_options(args) if args.cluster else None,
                     retries=args.retries, force=args.force, progress=not args.quiet,
                     log=print)
    except SceneError as exc:      # PointError names the point and the key
        error(f"invalid sweep: {exc}")
        return EXIT_INPUT
    except SweepError as exc:
        error(str(exc))
        return EXIT_INPUT
    except SweepInterrupted as exc:
        error(str(exc))
        return EXIT_SIGTERM if exc.signal == "SIGTERM" else EXIT_SIGINT
    records = rows.to_dict("records") if hasattr(rows, "to_dict") else rows
    counts = {s: sum(1 for r in records if r["status"] == s) for s in ("ok", "unstable")}
    failed = len(records) - counts["ok"] - counts["unstable"]
    tables = "results.csv + results-mean.csv" + (
        " + results.parquet" if (out / "results.parquet").exists() else "")
    print(f"sweep: {counts['ok']} ok, {counts['unstable']} unstable, {failed} failed -> "
          f"{out}/{tables}")
    for r in records:
        if r["status"] not in ("ok",):
            error(f"{r['run']}: {r['status']}: {r['message']}")
    return exit_status(records)
