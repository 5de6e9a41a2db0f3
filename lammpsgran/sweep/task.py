"""The Dask task: :func:`run_point` runs one point on a worker (resuming a killed attempt
from its checkpoint, clearing one that cannot be, only reading a finished one) and returns
its row, :func:`collect_row` (the point's keys, the manifest columns and the summary
observables)."""

from __future__ import annotations

import os
import shutil
import threading
from pathlib import Path

from .directory import run_state
from .grid import _is_number


_RUN_LOCK = threading.Lock()   # one run per process: LAMMPS runs chdir into its run dir


def _summary(rundir: Path) -> tuple[dict, str]:
    """``lammpsgran.analysis.summary.summarize(rundir)`` when that module exists: a flat dict
    of floats (``packing_fraction``, ``coordination``, ``pressure``, ... and ``<name>_err``)."""
    try:
        from lammpsgran.analysis.summary import summarize
    except ImportError as exc:
        return {}, f"lammpsgran.analysis.summary is not available: {exc}"
    try:
        values = summarize(rundir)
        return {str(k): (float(v) if _is_number(v) else v) for k, v in values.items()}, ""
    except Exception as exc:  # noqa: BLE001 - one analysis failing must not lose the row
        return {}, f"{type(exc).__name__}: {exc}"


def collect_row(job: dict, rundir, manifest=None, error: str = "",
                summary: bool = True) -> dict:
    """The results-table row of one run: the point's keys, the manifest columns and the
    summary observables (or ``summary_error``; none at all with ``summary=False``)."""
    rundir = Path(rundir)
    row = {"run": job["name"], **job["keys"]}
    if manifest is None and (rundir / "manifest.json").is_file():
        from lammpsgran.rundir.lifecycle import read_manifest
        try:
            manifest = read_manifest(rundir)   # a killed run reads "incomplete"
        except (OSError, ValueError):
            manifest = None
    if manifest is None:
        row.update(status="error", message=error or "no readable manifest.json",
                   wall_time=None, ns_per_atom_step=None, steps_done=None, steps=None,
                   dt=None)
        return row
    m = manifest
    status = "error" if error else m.status
    row.update(status=status, message=error or m.message,
               wall_time=m.wall_time, ns_per_atom_step=m.ns_per_atom_step,
               steps_done=m.steps_done, steps=m.steps, dt=m.dt)
    if status in ("ok", "unstable") and summary:
        values, err = _summary(rundir)
        row.update(values)
        if err:
            row["summary_error"] = err
    return row


def _stop_leftovers(rundir: Path) -> list[int]:
    """Kill the ``mpiexec``/``lmp`` processes of an earlier attempt still working in
    ``rundir`` (a killed worker leaves its ``--np`` children running: they would write into
    the directory this attempt is about to clear).  Returns their pids."""
    try:
        import psutil
    except ImportError:
        return []
    target = str(Path(rundir).resolve())
    killed = []
    for proc in psutil.process_iter(["pid", "cwd", "cmdline"]):
        try:
            cmd = " ".join(proc.info["cmdline"] or [])
            if proc.info["cwd"] == target and proc.info["pid"] != os.getpid() and \
                    any(w in cmd for w in ("lmp", "mpiexec", "hydra_pmi_proxy")):
                proc.kill()
                killed.append(proc)
        except (psutil.Error, OSError):
            continue
    psutil.wait_procs(killed, timeout=5)
    return [p.pid for p in killed]


def run_point(job: dict) -> dict:
    """Run one point on a worker and return its row.

    ``job``: ``name``, ``keys``, ``overrides`` (with the sweep's ``set`` first), ``scene``
    (parsed TOML), ``resolved`` (the point's resolved scene), ``rundir``, ``engine``, ``np``.
    A run directory left by a killed attempt is resumed from its last checkpoint
    (:func:`lammpsgran.engines.orchestrator.resume_run`), or cleared and run again when it
    cannot be; a finished one is only read (the task is
    idempotent: Dask may recompute a task whose result a dead worker held).  A run's own
    failure is a row (status ``error``/``unstable``), never an exception, so Dask retries
    only what the worker did not survive.
    """
    from lammpsgran.engines import orchestrator
    from lammpsgran.rundir import lifecycle
    rundir = Path(job["rundir"])
    with _RUN_LOCK:
        state = run_state(rundir, job["resolved"]).state
        # finished: a task recomputed after its result was lost, nothing to redo; running:
        # another process has it (its row says so; nothing here touches its directory)
        if state in (lifecycle.FINISHED, lifecycle.RUNNING):
            return collect_row(job, rundir)
        manifest, error = None, ""
        if state == lifecycle.INTERRUPTED:
            _stop_leftovers(rundir)
            try:   # from its newest checkpoint, or from step 0 in place when it has none
                manifest = orchestrator.resume_run(rundir, nprocs=job["np"], progress=False)
            except Exception:  # noqa: BLE001 - a resume that cannot resume restarts instead
                manifest = None
        if manifest is None:
            if state != lifecycle.NEW and rundir.exists():
                _stop_leftovers(rundir)
                shutil.rmtree(rundir)
            try:
                manifest = orchestrator.run_scene(job["scene"], rundir, engine=job["engine"],
                                                  overrides=job["overrides"],
                                                  nprocs=job["np"], progress=False)
            except Exception as exc:  # noqa: BLE001 - recorded in the table, the sweep goes on
                error = f"{type(exc).__name__}: {exc}"
        return collect_row(job, rundir, None if error else manifest, error)
