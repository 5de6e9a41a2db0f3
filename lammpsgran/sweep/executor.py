"""The executor: :class:`SweepExecutor` submits a sweep's unfinished runs to a Dask client
you own (or any ``concurrent.futures.Executor``), :class:`SweepJob` follows them, writes the
table as they finish, keeps the rows of finished runs, and stops at a signal."""

from __future__ import annotations

import csv
import time
import uuid
from pathlib import Path

from .definition import SweepSpec, define
from .directory import Plan, prepare, run_state
from .errors import SweepError
from .signals import _STOP
from .table import MANIFEST_COLUMNS, as_table, read_table, write_table
from .task import collect_row, run_point

DEFAULT_RETRIES = 2


def _is_dask_client(obj) -> bool:
    try:
        from distributed import Client
    except ImportError:
        return False
    return isinstance(obj, Client)


class SweepExecutor:
    """Submit sweeps to an executor you own: a ``distributed.Client`` (tasks get a unique
    key, ``pure=False`` and ``retries``), or any ``concurrent.futures.Executor``.

    >>> from distributed import Client, LocalCluster
    >>> client = Client(LocalCluster(n_workers=2, threads_per_worker=1))
    >>> job = SweepExecutor(client).submit("box", {"contact.mu": [0.1, 0.5]}, "sw",
    ...                                    set=["run.steps=500"])
    >>> table = job.result()            # blocks; results.csv is written as runs finish

    Workers must run one task per process at a time (``threads_per_worker=1``): a LAMMPS
    run changes the process's working directory.  Runs in one process are serialised.
    """

    def __init__(self, client, *, retries: int = DEFAULT_RETRIES):
        if isinstance(retries, bool) or not isinstance(retries, int) or retries < 0:
            raise SweepError("--retries", retries, "must be a whole number >= 0")
        self.client, self.retries = client, retries
        self._dask = _is_dask_client(client)

    def submit(self, scene, grid=None, out="sweep", *, force: bool = False, **define_kw):
        """Validate the sweep, prepare ``out`` and submit every unfinished run; returns a
        :class:`SweepJob`.  ``scene`` may be a :class:`SweepSpec` (then ``grid`` is unused)."""
        spec = scene if isinstance(scene, SweepSpec) else define(scene, grid, **define_kw)
        plan = prepare(spec, out, force=force)
        return SweepJob(self, plan)

    def _submit(self, job: dict, token: str):
        if self._dask:
            return self.client.submit(run_point, job, key=f"lammpsgran-run-{job['name']}-{token}",
                                      pure=False, retries=self.retries)
        return self.client.submit(run_point, job)


class SweepJob:
    """A submitted sweep: ``futures`` (run name -> future), ``done()``, ``result()``,
    ``cancel()``.  Finished runs that were skipped are collected by the driver."""

    def __init__(self, executor: SweepExecutor, plan: Plan):
        self.executor, self.plan = executor, plan
        self.token = uuid.uuid4().hex[:8]
        self.rows: dict[str, dict] = {}
        self.futures = {j["name"]: executor._submit(j, self.token) for j in plan.todo}
        self.skipped = [j for j in plan.jobs if j["name"] not in self.futures]
        self.failed = 0

    @property
    def out(self) -> Path:
        """The sweep directory (``sweep.toml``, one run directory per run, the tables)."""
        return self.plan.out

    @property
    def total(self) -> int:
        """Every run of the sweep (points x seeds), those finished before included."""
        return len(self.plan.jobs)

    def done(self) -> bool:
        """True when every submitted run has finished (ok, unstable, failed or cancelled)."""
        return all(f.done() for f in self.futures.values())

    def running(self) -> int:
        """How many runs are executing now (Dask: tasks a worker processes; at most its
        threads)."""
        pending = [f for f in self.futures.values() if not f.done()]
        if not pending:
            return 0
        if self.executor._dask:
            try:
                mine = {f.key for f in pending}
                client = self.executor.client
                busy = sum(len(mine.intersection(keys)) for keys in client.processing().values())
                return min(busy, sum(client.nthreads().values()))
            except Exception:  # noqa: BLE001 - a progress figure, never fatal
                return 0
        return sum(1 for f in pending if getattr(f, "running", lambda: False)())

    def cancel(self) -> None:
        """Cancel the runs not finished yet (each future's ``cancel()``); re-running the
        sweep judges their run directories again (resume, or run from the start)."""
        for f in self.futures.values():
            f.cancel()

    def _row_of(self, name: str, fut) -> dict:
        job = next(j for j in self.plan.jobs if j["name"] == name)
        try:
            exc = fut.exception()
        except Exception as e:  # noqa: BLE001 - a cancelled future raises here
            exc = e
        if exc is None:
            return fut.result()
        kind = type(exc).__name__
        why = (f"the worker running this point died too often ({exc})" if kind == "KilledWorker"
               else f"{kind}: {exc}")
        return collect_row(job, job["rundir"], None, why)

    def table_rows(self) -> list[dict]:
        """Every point's row in order; runs not finished yet have status ``pending``."""
        rows = []
        for j in self.plan.jobs:
            rows.append(self.rows.get(j["name"]) or {
                "run": j["name"], **j["keys"], "status": "pending", "message": "not run yet"})
        return rows

    def write(self) -> list[Path]:
        """Write ``results.csv`` (and ``results-mean.csv``, ``results.parquet`` when pyarrow
        is installed) from the rows so far; returns the files written."""
        return write_table(self.table_rows(), self.out, self.plan.spec.keys)

    def result(self, timeout: float | None = None, progress: bool = False, poll: float = 0.25):
        """Wait for every run, writing ``results.csv`` as they finish; returns the table
        (pandas DataFrame, or a list of dicts without pandas)."""
        t0 = time.monotonic()
        _optional_imports()
        bar = _Bar(self.total, len(self.skipped), progress)
        try:
            previous = _previous_rows(self.out)
            for j in self.skipped:
                self.rows[j["name"]] = _kept_row(j, previous.get(j["name"])) \
                    or collect_row(j, j["rundir"])
                self.failed += self.rows[j["name"]]["status"] not in ("ok", "unstable")
            pending = dict(self.futures)
            last_write, last_running = 0.0, 0.0
            while pending:
                if _STOP.is_set():
                    raise KeyboardInterrupt
                finished = [n for n, f in pending.items() if f.done()]
                for name in finished:
                    fut = pending.pop(name)
                    row = self._row_of(name, fut)
                    if hasattr(fut, "release"):   # the row is kept here; the worker's copy can go
                        fut.release()
                    self.rows[name] = row
                    self.failed += row["status"] not in ("ok", "unstable")
                    bar.update(1)
                now = time.monotonic()
                if finished and now - last_write > 2.0:
                    self.write()
                    last_write = now
                if now - last_running > 1.0:
                    bar.postfix(self.running(), self.failed)
                    last_running = now
                if timeout is not None and now - t0 > timeout:
                    raise TimeoutError(f"sweep not finished after {timeout} s "
                                       f"({len(pending)} runs pending)")
                if pending and not finished:
                    time.sleep(poll)
            bar.postfix(0, self.failed)
        except KeyboardInterrupt:
            # runs that finished after the last poll are in their directories: put them in
            # the table from their manifests (no analysis: stopping must be quick)
            for j in self.plan.jobs:
                if j["name"] not in self.rows and \
                        run_state(j["rundir"], j["resolved"]).state == "finished":
                    self.rows[j["name"]] = collect_row(j, j["rundir"], summary=False)
            raise
        finally:
            bar.close()
            self.write()
        return as_table(self.table_rows(), self.plan.spec.keys)


def _previous_rows(out: Path) -> dict:
    """The rows of the ``results.csv`` already in ``out`` by run name ({} when none)."""
    try:
        return {str(r.get("run")): r for r in read_table(out)}
    except (OSError, ValueError, csv.Error):
        return {}


def _kept_row(job: dict, row: dict | None) -> dict | None:
    """``row`` (from the previous ``results.csv``) when it is still the row of the finished
    run in the job's directory, so that a re-run of a finished sweep does not analyse every
    run again: its keys are the point's and its manifest columns are those of the manifest
    now there (the wall time, to the last digit, fingerprints a run: any new segment changes
    it).  None otherwise, and the row is rebuilt from the directory."""
    if row is None or row.get("summary_error"):
        return None
    from lammpsgran.rundir.lifecycle import read_manifest
    try:
        m = read_manifest(job["rundir"])
    except (OSError, ValueError):
        return None
    if any(row.get(k) != v for k, v in job["keys"].items()) or any(
            row.get(k) != getattr(m, k) for k in MANIFEST_COLUMNS if k != "message") \
            or (row.get("message") or "") != (m.message or ""):
        return None
    return row


def _optional_imports() -> None:
    """Import pyarrow and pandas (when installed) before the long wait, not in the middle
    of writing a table after an interrupt."""
    for name in ("pyarrow.parquet", "pandas"):
        try:
            __import__(name)
        except ImportError:
            pass


class _Bar:
    """One tqdm bar on stderr over runs: done (skipped runs count as done), running, failed
    and tqdm's time left."""

    def __init__(self, total: int, initial: int, enabled: bool):
        from lammpsgran.progress import bar
        self.bar = bar(total, "sweep", "run", enabled=enabled, initial=initial,
                       smoothing=0.1, mininterval=0.1)
        self.postfix(0, 0)

    def update(self, n: int) -> None:
        if self.bar is not None:
            self.bar.update(n)

    def postfix(self, running: int, failed: int) -> None:
        if self.bar is not None:
            self.bar.set_postfix_str(f"running {running}, failed {failed}")

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
