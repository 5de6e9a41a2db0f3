""":func:`sweep`: run a sweep to completion, blocking -- define it, prepare its directory,
start a session (or use your client), run every unfinished point, and on Ctrl-C or SIGTERM
stop the workers, keep the finished runs and raise :class:`SweepInterrupted`."""

from __future__ import annotations

from .clusters import CLUSTERS, _probe, _Session, start_session
from .definition import define
from .directory import prepare
from .errors import SweepError, SweepInterrupted
from .executor import DEFAULT_RETRIES, SweepExecutor, SweepJob
from .signals import _SIGNAL, _stop_on_signals
from lammpsgran.engines import DEFAULT_ENGINE  # noqa: E402


def _quiet_teardown():
    """After Ctrl-C/SIGTERM the driver closes connections its workers are still using:
    Dask and Tornado log that as errors with tracebacks ("Error in batched write", a
    closed stream).  Stopping on purpose is said once, by :class:`SweepInterrupted`.
    Returns the function that gives the loggers their levels back (a notebook's next sweep
    logs as before)."""
    import logging
    roots = ("distributed", "tornado", "asyncio")
    names = [n for n in list(logging.root.manager.loggerDict)
             if n.split(".")[0] in roots] + list(roots)
    # children Dask's config gives a level of their own too
    levels = {name: logging.getLogger(name).level for name in names}
    for name in names:
        logging.getLogger(name).setLevel(logging.CRITICAL + 1)

    def restore() -> None:
        for name, level in levels.items():
            logging.getLogger(name).setLevel(level)
    return restore


def sweep(scene, grid=None, out="sweep", *, set=None, zip=False, seeds=1, engine=DEFAULT_ENGINE,
          np=1, workers=None, scheduler=None, cluster=None, cluster_options=None,
          client=None, retries=DEFAULT_RETRIES, force=False, progress=False, log=None):
    """Run a sweep to completion and return its table (a pandas DataFrame if pandas is
    installed, else a list of dicts; one row per run, also in ``OUT/results.csv``).

    ``scene``, ``grid``, ``set``, ``zip``, ``seeds``: see :func:`define`.  ``engine`` and
    ``np`` (MPI ranks per run) as in :func:`lammpsgran.run`.  Where it runs: ``client`` (your
    own ``distributed.Client``), else ``scheduler`` (an address), else ``cluster`` (``slurm``,
    ``pbs``, ``lsf`` with ``cluster_options`` for :func:`jobqueue_cluster` plus ``jobs``),
    else a LocalCluster of ``workers`` processes.  ``retries`` bounds the re-runs of a task
    whose worker died.  Re-running the same sweep into ``out`` resumes it; another sweep's
    ``out`` is refused unless ``force``.  ``log`` (a callable taking a line) gets the
    start-up lines (the CLI prints them).  Ctrl-C or SIGTERM stop the workers, keep the
    finished runs and raise :class:`SweepInterrupted`.
    """
    say = log or (lambda line: None)
    spec = define(scene, grid, set=set, zip=zip, seeds=seeds, engine=engine, np=np)
    if client is None and scheduler is not None:
        if cluster is not None:
            raise SweepError("--scheduler", scheduler, "give --scheduler or --cluster, not both")
        _probe(scheduler)             # before the sweep directory is touched
    if client is None and cluster is not None and cluster not in CLUSTERS + ("local",):
        raise SweepError("--cluster", cluster, "must be one of " + ", ".join(CLUSTERS))
    plan = prepare(spec, out, force=force)
    say(f"sweep: {plan.describe()}")
    session = None
    job = None
    restore_logging = None
    with _stop_on_signals():
        try:
            if plan.todo:
                if client is not None:
                    session = _Session(client, None, "your client", False)
                else:
                    session = start_session(workers=workers, scheduler=scheduler,
                                            cluster=cluster, cluster_options=cluster_options,
                                            np=np, runs=len(plan.todo), retries=retries)
                say(f"sweep: running on {session.description}")
                link = session.dashboard()
                say(f"sweep: Dask dashboard at {link}" if link else
                    "sweep: no Dask dashboard (pip install 'bokeh>=3.1' for one)")
            # with nothing to run no cluster is started and the executor is never asked
            executor = SweepExecutor(session.client if session else None, retries=retries)
            job = SweepJob(executor, plan)
            return job.result(progress=progress)
        except KeyboardInterrupt:
            restore_logging = _quiet_teardown()
            if session is not None and session.owns_cluster:
                session.stop_workers()
            elif job is not None:
                job.cancel()
            finished = 0
            if job is not None:
                finished = sum(1 for r in job.rows.values() if r["status"] != "pending")
            raise SweepInterrupted(finished, len(plan.jobs), plan.out, _SIGNAL["name"]) \
                from None
        finally:
            try:
                if session is not None and client is None:
                    session.close()
                elif session is not None:
                    for f in (job.futures.values() if job else []):
                        if not f.done():
                            f.cancel()
            finally:
                if restore_logging is not None:
                    restore_logging()
