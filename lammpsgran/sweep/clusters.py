"""Where a sweep runs: :func:`start_session` (a Dask client on a scheduler address, a
dask-jobqueue cluster, or a new LocalCluster), :func:`jobqueue_cluster` (SLURM, PBS, LSF) and
:func:`local_workers` (the workers that fit the cores)."""

from __future__ import annotations

import os
import re
import signal
from dataclasses import dataclass
from typing import Any

from .errors import SweepError
from .executor import DEFAULT_RETRIES

CLUSTERS = ("slurm", "pbs", "lsf")


def local_workers(np: int = 1, cores: int | None = None) -> int:
    """Workers that fit: the usable cores over each run's MPI ranks (at least 1)."""
    if cores is None:
        try:
            cores = len(os.sched_getaffinity(0))
        except AttributeError:
            cores = os.cpu_count() or 1
    return max(1, cores // max(1, np))


def _require_distributed():
    try:
        import distributed  # noqa: F401
    except ImportError as exc:
        raise SweepError("sweep", "dask.distributed", "is not installed: pip install "
                         "'dask[distributed]' (the sweep runs its points as Dask tasks)") \
            from exc


def jobqueue_cluster(kind: str, *, np: int = 1, workers_per_job: int = 1,
                     queue: str | None = None, account: str | None = None,
                     walltime: str | None = None, memory: str = "4GB",
                     prologue=(), directives=(), interface: str | None = None,
                     local_directory: str | None = None, python: str | None = None,
                     retries: int = DEFAULT_RETRIES, **extra):
    """A dask-jobqueue cluster (``slurm``, ``pbs``, ``lsf``) whose jobs each hold
    ``workers_per_job`` single-threaded workers and ``workers_per_job * np`` cores (each
    run has ``np`` MPI ranks).  Nothing is submitted until ``cluster.scale(jobs=N)``;
    ``cluster.job_script()`` shows what would be.  ``extra`` goes to the cluster class
    unchanged (e.g. ``job_extra_directives``, ``log_directory``)."""
    try:
        import dask_jobqueue
    except ImportError as exc:
        raise SweepError("--cluster", kind, "needs dask-jobqueue, which is not installed: "
                         "pip install 'lammpsgran[cluster]' (or pip install dask-jobqueue)") \
            from exc
    import dask
    classes = {"slurm": "SLURMCluster", "pbs": "PBSCluster", "lsf": "LSFCluster",
               "local": "LocalCluster"}
    if kind not in classes:
        raise SweepError("--cluster", kind, "must be one of " + ", ".join(CLUSTERS))
    if kind == "local":
        from dask_jobqueue.local import LocalCluster as cls
    else:
        cls = getattr(dask_jobqueue, classes[kind])
    cpus = workers_per_job * np
    kw: dict = dict(cores=workers_per_job, processes=workers_per_job, memory=memory,
                    job_script_prologue=list(prologue),
                    job_extra_directives=list(directives) + list(extra.pop(
                        "job_extra_directives", [])),
                    scheduler_options={"dashboard_address": ":0"}, **extra)
    if walltime:
        kw["walltime"] = walltime
    if queue:
        kw["queue"] = queue
    if interface:
        kw["interface"] = interface
    if local_directory:
        kw["local_directory"] = local_directory
    if python:
        kw["python"] = python
    if kind == "slurm":
        kw["job_cpu"] = cpus
        if account:
            kw["account"] = account
    elif kind == "pbs":
        kw["resource_spec"] = f"select=1:ncpus={cpus}:mem={memory}"
        if account:
            kw["account"] = account
    elif kind == "lsf":
        kw["ncpus"] = cpus
        if account:
            kw["project"] = account
    elif kind == "local":     # dask-jobqueue's stand-in: jobs are local subprocesses
        kw.pop("job_script_prologue")
        kw.pop("job_extra_directives")
    with dask.config.set({"distributed.scheduler.allowed-failures": retries,
                          "distributed.scheduler.worker-saturation": 1.0}):
        return cls(**kw)


@dataclass
class _Session:
    client: Any
    cluster: Any
    description: str
    owns_cluster: bool

    def dashboard(self) -> str | None:
        """The dashboard's address, or None.  Without bokeh a scheduler still serves the
        address, with a page asking for bokeh: for a scheduler of ours, say so instead."""
        try:
            info = self.client.scheduler_info()
            if "dashboard" not in info.get("services", {}):
                return None
        except Exception:  # noqa: BLE001 - informative only
            return None
        if self.owns_cluster:
            import importlib.util
            if importlib.util.find_spec("bokeh") is None:
                return None
        return self.client.dashboard_link

    def stop_workers(self) -> None:
        """Kill our LocalCluster's worker processes at once (on Ctrl-C / SIGTERM): a
        graceful close would wait for runs that are to be thrown away anyway."""
        workers = getattr(self.cluster, "workers", {}) if self.owns_cluster else {}
        for w in list(workers.values()):
            pid = getattr(w, "pid", None)
            if hasattr(w, "close_gracefully"):
                w.close_gracefully(reason="lammpsgran-sweep-interrupted")   # no restart
            if pid:
                try:
                    os.kill(pid, signal.SIGKILL)
                except OSError:
                    pass

    def close(self) -> None:
        try:
            self.client.close()
        finally:
            if self.owns_cluster and self.cluster is not None:
                self.cluster.close()


def _probe(address: str) -> None:
    """Fail at once when nothing listens at a tcp:// address (Dask's client would retry for
    its whole timeout)."""
    import socket
    m = re.fullmatch(r"(?:tcp://)?\[?([^\]/]+?)\]?:(\d+)/?", address.strip())
    if not m:
        if address.startswith(("tcp://", "tls://", "ucx://", "inproc://", "ws://", "wss://")) \
                or "://" in address:
            return                      # other protocols: let Dask try
        raise SweepError("--scheduler", address, "must be an address like "
                         "tcp://10.0.0.5:8786 (host:port)")
    try:
        socket.create_connection((m.group(1), int(m.group(2))), timeout=10).close()
    except OSError as exc:
        raise SweepError("--scheduler", address, f"no Dask scheduler answers there ({exc})"
                         ) from None


def start_session(*, workers: int | None = None, scheduler: str | None = None,
                  cluster: str | None = None, cluster_options: dict | None = None,
                  np: int = 1, runs: int | None = None,
                  retries: int = DEFAULT_RETRIES) -> _Session:
    """A Dask client: on ``scheduler`` (an address), on a dask-jobqueue ``cluster`` scaled to
    ``cluster_options['jobs']`` jobs, or on a new LocalCluster of ``workers`` processes
    (default: the cores over ``np``, at most ``runs``), one thread each."""
    _require_distributed()
    import dask
    from distributed import Client, LocalCluster
    if sum(x is not None for x in (scheduler, cluster)) > 1:
        raise SweepError("--scheduler", scheduler, "give --scheduler or --cluster, not both")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or workers < 1):
        raise SweepError("--workers", workers, "must be a whole number >= 1")
    if scheduler is not None:
        _probe(scheduler)
        try:
            client = Client(scheduler, timeout="30s")
        except OSError as exc:
            raise SweepError("--scheduler", scheduler, f"no Dask scheduler answers there ({exc})"
                             ) from None
        n = len(client.scheduler_info().get("workers", {}))
        return _Session(client, None, f"scheduler {scheduler} ({n} workers now)", False)
    if cluster is not None:
        opts = dict(cluster_options or {})
        jobs = int(opts.pop("jobs", 0) or (workers or 1))
        c = jobqueue_cluster(cluster, np=np, retries=retries, **opts)
        c.scale(jobs=jobs)
        return _Session(Client(c), c, f"{cluster} cluster, {jobs} job(s) of "
                                      f"{opts.get('workers_per_job', 1)} worker(s)", True)
    n = workers or min(local_workers(np), max(1, runs or 1))
    # allowed-failures bounds how often a task whose worker died is rescheduled; saturation
    # 1.0 keeps each single-threaded worker to one task, so a dying worker takes only its
    # running run with it and queued runs stay free for the others
    with dask.config.set({"distributed.scheduler.allowed-failures": retries,
                          "distributed.scheduler.worker-saturation": 1.0}):
        c = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                         dashboard_address=":0", host="127.0.0.1")
    client = Client(c)
    from lammpsgran.sweep.worker_plugins import DieWithDriver
    client.register_plugin(DieWithDriver())
    return _Session(client, c, f"{n} local worker process{'es' if n > 1 else ''}", True)
