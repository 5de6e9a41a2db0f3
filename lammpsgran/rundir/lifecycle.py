"""How a run is going, or how it ended, even when its process was killed outright.

While a run is going its directory holds ``run.lock``: JSON with the process id, the host,
the start time and a heartbeat (time and last completed step, rewritten every few seconds
from the progress callback).  A run that ends in any way -- done, unstable, error, Ctrl-C or
SIGTERM -- removes it after writing its final ``manifest.json``.  So a manifest that still
says ``running`` beside a lock whose process is gone is a run that was killed (SIGKILL, a
crash, a power cut); :func:`annotate` turns it into ``status: incomplete`` with the step the
files reach and the wall time up to the last heartbeat, and every reader
(:func:`read_manifest` here, which ``lammpsgran.rundir`` exports, ``open_run``, ``report``)
sees that; only :func:`lammpsgran.rundir.manifest.read_manifest` gives the file as written.
"""

from __future__ import annotations

import dataclasses
import json
import os
import socket
import time
import tomllib
from dataclasses import dataclass
from pathlib import Path

from lammpsgran.errors import MessageInputError
from lammpsgran.rundir import format as _format
from lammpsgran.rundir import manifest as _manifest
from lammpsgran.rundir.manifest import MANIFEST, Manifest

LOCK = "run.lock"
HEARTBEAT_EVERY = 2.0        # s between heartbeat writes
#: a lock written on another host whose heartbeat is older than this is taken as dead
STALE_AFTER = 600.0          # s

SIGNAL_EXIT = {"SIGINT": 130, "SIGTERM": 143}


def _now() -> float:
    return time.time()


def write_lock(rundir, *, step: int = 0, started: float | None = None) -> dict:
    """Write ``run.lock`` in ``rundir`` for this process, atomically (a temporary file
    renamed): ``pid``, ``host``, ``started`` (epoch seconds; None: now), ``heartbeat`` (now)
    and the last completed ``step``.  Returns what it wrote."""
    info = {"pid": os.getpid(), "host": socket.gethostname(),
            "started": started if started is not None else _now(), "heartbeat": _now(),
            "step": int(step)}
    _write(Path(rundir) / LOCK, info)
    return info


def _write(path: Path, info: dict) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(info) + "\n")
    os.replace(tmp, path)


def read_lock(rundir) -> dict | None:
    """The ``run.lock`` of ``rundir`` as written by :func:`write_lock`, or None when there
    is none or it cannot be read as JSON."""
    path = Path(rundir) / LOCK
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def remove_lock(rundir) -> None:
    """Delete ``run.lock`` from ``rundir`` (nothing to do when it is gone)."""
    (Path(rundir) / LOCK).unlink(missing_ok=True)


class Heartbeat:
    """Rewrites ``run.lock`` with the last completed step, at most every ``HEARTBEAT_EVERY``
    seconds (one ``time.monotonic()`` per call otherwise)."""

    def __init__(self, rundir, started: float, step: int = 0):
        # absolute: the in-process LAMMPS engine runs with the run directory as cwd
        self.rundir = Path(rundir).resolve()
        self.info = write_lock(self.rundir, step=step, started=started)
        self.next = time.monotonic() + HEARTBEAT_EVERY

    def __call__(self, step: int) -> None:
        t = time.monotonic()
        if t < self.next:
            return
        self.next = t + HEARTBEAT_EVERY
        self.info.update(heartbeat=_now(), step=int(step))
        try:
            _write(self.rundir / LOCK, self.info)
        except OSError:
            pass     # a full disk must not kill the run; the dumps will say where it got


def _dead_or_reused(pid: int, started: float | None) -> bool:
    """True when ``pid`` exists but is not the live writer of a lock: a zombie (killed, not
    yet reaped: an orphan of a killed Dask nanny stays one where nothing reaps it) or a new
    process that reused the number after the writer died (it started after the lock did)."""
    try:
        import psutil
    except ImportError:
        psutil = None
    if psutil is not None:
        try:
            proc = psutil.Process(pid)
            if proc.status() == psutil.STATUS_ZOMBIE:
                return True
            # the writer existed when it wrote its lock's start (this segment's start)
            return started is not None and proc.create_time() > float(started) + 1.0
        except psutil.NoSuchProcess:
            return True
        except (psutil.Error, OSError, ValueError, TypeError):
            return False
    try:    # no psutil: Linux's /proc says a zombie's state is Z
        stat = Path(f"/proc/{pid}/stat").read_text()
        return stat.rsplit(")", 1)[1].split()[0] == "Z"
    except (OSError, IndexError):
        return False


def lock_alive(lock: dict) -> bool:
    """Is the process that wrote ``lock`` still running?  On another host: its heartbeat is
    younger than ``STALE_AFTER``.  Here: its pid exists and is neither a zombie nor a process
    that reused the number."""
    if lock.get("host") != socket.gethostname():
        return _now() - float(lock.get("heartbeat", 0)) < STALE_AFTER
    try:
        pid = int(lock["pid"])
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, KeyError, ValueError, TypeError):
        return True
    return not _dead_or_reused(pid, lock.get("started"))


def holder(lock: dict) -> str:
    """Who holds a lock, for a message: "pid 4711 on host node3, last heartbeat 12 s ago"."""
    age = _now() - float(lock.get("heartbeat", _now()))
    return (f"pid {lock.get('pid', '?')} on host {lock.get('host', '?')}, last heartbeat "
            f"{age:.0f} s ago")


def last_step_on_disk(rundir) -> int | None:
    """The last step ``thermo.csv`` records (written with every frame), or None."""
    steps = _format.read_thermo(rundir).get("step")
    return int(steps[-1]) if steps is not None and len(steps) else None


def read_manifest(rundir) -> Manifest:
    """``manifest.json`` with what the run directory says beyond it (:func:`annotate`): a run
    killed outright reads as ``status: incomplete``, with the step and wall time it reached."""
    return annotate(_manifest.read_manifest(rundir), rundir)


def annotate(manifest: Manifest, rundir) -> Manifest:
    """``manifest`` with what the run directory says beyond it: a ``running`` manifest whose
    lock is dead becomes ``status: incomplete``, with ``steps_done`` the last step on disk,
    ``wall_time`` up to the last heartbeat and ``message`` saying where it stopped."""
    m = manifest
    if m.status != "running":
        return m
    lock = read_lock(rundir)
    if lock is not None and lock_alive(lock):
        return dataclasses.replace(
            m, steps_done=max(int(lock.get("step", 0)), m.steps_done or 0),
            wall_time=_now() - float(lock.get("started", _now())))
    step = last_step_on_disk(rundir)
    if step is None and lock is not None:
        step = int(lock.get("step", 0))
    m = dataclasses.replace(m, status="incomplete", steps_done=step)
    if lock is not None:
        m.wall_time = float(lock.get("heartbeat", 0)) - float(lock.get("started", 0))
        m.last_heartbeat = time.strftime("%Y-%m-%dT%H:%M:%S%z",
                                         time.localtime(float(lock.get("heartbeat", 0))))
    m.message = (f"{m.completion}: the process (pid {lock.get('pid') if lock else '?'}) "
                 f"was killed; `lammpsgran resume {Path(rundir)}` continues it")
    return m


# ---------------------------------------------------------------- where a run stands
NEW, RUNNING, INTERRUPTED, FINISHED, FAILED = "new", "running", "interrupted", "finished", \
    "failed"
STATES = (NEW, RUNNING, INTERRUPTED, FINISHED, FAILED)


@dataclass(frozen=True)
class RunState:
    """Where the run in a directory stands: the one judgment ``sweep``, ``resume``,
    ``report`` and the studies share (:func:`run_state`).

    ``state``: ``new`` (no run there), ``running`` (a live ``run.lock``), ``interrupted``
    (stopped by a signal, killed outright, or shorter than its ``steps``: it continues from
    ``checkpoint``, or from step 0 when that is None), ``finished`` (a result: ``ok`` with
    its last segment at the final step, however many segments it took, or ``unstable``: the
    same scene goes unstable at the same step again) or ``failed`` (status ``error``, or a
    manifest that cannot be read).  ``status`` is the manifest's (after :func:`annotate`),
    ``steps_done``/``steps`` in steps, ``checkpoint`` the step of the newest complete
    checkpoint (None: none), ``segments`` the stretches of running so far and ``gaps`` those
    that were killed (no status: a later segment covered them)."""

    state: str
    status: str | None = None
    steps_done: int | None = None
    steps: int | None = None
    checkpoint: int | None = None
    segments: int = 0
    gaps: int = 0
    message: str = ""

    @property
    def resumable(self) -> bool:
        """Interrupted with a checkpoint to continue from."""
        return self.state == INTERRUPTED and self.checkpoint is not None

    def describe(self) -> str:
        """One phrase: "finished (300 of 300 steps, 2 segments, 1 killed)", "interrupted
        at step 2000 of 6000 (resumes from its checkpoint at step 1500)", ..."""
        if self.state == NEW:
            return "not started"
        of = f"{self.steps_done if self.steps_done is not None else '?'} of {self.steps} steps"
        more = ""
        if self.segments > 1:
            more = f", {self.segments} segments" + (f", {self.gaps} killed" if self.gaps
                                                    else "")
        if self.state == FINISHED:
            return f"finished {self.status} ({of}{more})"
        if self.state == RUNNING:
            return f"running (at step {self.steps_done} of {self.steps})"
        if self.state == INTERRUPTED:
            where = (f"resumes from its checkpoint at step {self.checkpoint}"
                     if self.checkpoint is not None else "no checkpoint: restarts from step 0")
            return f"interrupted at {of} ({where}{more})"
        return f"failed ({self.status}: {self.message})" if self.message else \
            f"failed ({self.status})"


def run_state(rundir) -> RunState:
    """How the run in ``rundir`` stands (:class:`RunState`), from its files alone: the
    manifest (annotated: a killed run reads ``incomplete``), its segments and its
    checkpoints.  Nothing is written."""
    rundir = Path(rundir)
    if not rundir.is_dir() or not any(rundir.iterdir()):
        return RunState(NEW)
    from lammpsgran.rundir.checkpoint import list_checkpoints
    if not (rundir / MANIFEST).is_file():
        # killed before its first manifest (while packing): nothing to continue from
        return RunState(INTERRUPTED, message="no manifest.json: the run never started")
    try:
        m = read_manifest(rundir)
    except (OSError, ValueError) as exc:
        return RunState(FAILED, message=f"manifest.json cannot be read ({exc})")
    status, steps, done = m.status, m.steps, m.steps_done
    segs = m.segments
    gaps = sum(1 for g in segs[:-1] if g.status is None)
    cks = [c.step for c in list_checkpoints(rundir) if steps is None or c.step <= steps]
    common = dict(status=status, steps_done=done, steps=steps, segments=len(segs), gaps=gaps,
                  checkpoint=cks[-1] if cks else None, message=m.message)
    if status == "running":
        return RunState(RUNNING, **common)
    if status == "ok":
        last_to = segs[-1].to_step if segs else done
        if steps is not None and done == steps and last_to == steps:
            return RunState(FINISHED, **common)
        return RunState(INTERRUPTED, **common)    # ok but short: run.steps was raised
    if status == "unstable":
        return RunState(FINISHED, **common)
    if status in ("interrupted", "incomplete"):
        return RunState(INTERRUPTED, **common)
    return RunState(FAILED, **common)


def _stored_scene(rundir) -> dict | None:
    try:
        return tomllib.loads((Path(rundir) / "scene.toml").read_text())
    except (OSError, tomllib.TOMLDecodeError):
        return None


def _same_but_run(rundir, stored: dict, scene: dict, free=()) -> bool:
    """``stored`` equals ``scene`` except the ``run`` keys in ``free``, and except that a
    resume writes ``run.dump_every`` out (a 0 would follow a new length): a stored interval
    equal to the one the run used (the manifest's) matches a 0."""
    want_run, have_run = dict(scene.get("run", {})), dict(stored.get("run", {}))
    for k in free:
        want_run.pop(k, None), have_run.pop(k, None)
    if want_run.get("dump_every") != have_run.get("dump_every"):
        if want_run.get("dump_every") != 0:
            return False
        try:
            used = _manifest.read_manifest(rundir).dump_every
        except (OSError, ValueError):
            return False
        if have_run.get("dump_every") != used:
            return False
        want_run.pop("dump_every"), have_run.pop("dump_every", None)
    return {**stored, "run": have_run} == {**scene, "run": want_run}


def same_scene(rundir, scene: dict) -> bool:
    """Does the run in ``rundir`` run ``scene`` (a resolved scene as a dict, as
    ``Scene.to_dict()``)?  Its ``scene.toml`` must equal it, except that a resume writes
    ``run.dump_every`` out (a 0 would follow a new length): a stored interval equal to the
    one the run used (the manifest's) matches a 0."""
    stored = _stored_scene(rundir)
    if stored is None:
        return False
    return stored == scene or _same_but_run(rundir, stored, scene)


def extends_scene(rundir, scene: dict) -> bool:
    """Does the run in ``rundir`` run ``scene`` for longer: its ``scene.toml`` equal to
    ``scene`` (as :func:`same_scene` judges) but for a longer ``run.duration`` or
    ``run.steps``, the same key set in both?  That is a run extended by ``resume`` (``--steps``
    or ``--set run.duration=``): it continued from its checkpoint at ``scene``'s end, so its
    first part is ``scene``'s run, bit for bit, and the rest is more of the same physics."""
    stored = _stored_scene(rundir)
    if stored is None:
        return False
    want, have = scene.get("run", {}), stored.get("run", {})
    for key in ("duration", "steps"):
        w, h = want.get(key), have.get(key)
        if isinstance(w, (int, float)) and isinstance(h, (int, float)) and h > w > 0:
            return _same_but_run(rundir, stored, scene, free=(key,))
    return False


# ---------------------------------------------------------------- claiming a directory
class RunDirError(MessageInputError):
    """A run directory that cannot be used as asked (the command line exits with status 2)."""


#: what lammpsgran writes into a run directory whatever the engine; ``--force`` removes these,
#: the files the engines write themselves (``Engine.artifacts``, which the orchestrator
#: passes to :func:`claim`) and nothing else
ARTIFACTS = ("scene.toml", MANIFEST, "traj.dump",
             "contacts.dump", "traj.dump.gz", "contacts.dump.gz", "thermo.csv", LOCK,
             "report.html", "figures", "checkpoint", "photoelastic_*.png", "manifest.json.tmp",
             LOCK + ".tmp", "*.dump.gz.tmp")


def is_run_dir(path) -> bool:
    """Whether ``path`` holds a run's files: a ``manifest.json`` or a ``scene.toml``."""
    p = Path(path)
    return (p / MANIFEST).exists() or (p / "scene.toml").exists()


def describe(path) -> str:
    """"a run of scene 'box' (lammps, ok, 7651 of 7651 steps)" for the run in ``path``."""
    try:
        m = read_manifest(path)
    except (OSError, ValueError):
        return "files of an earlier run"
    return f"a run of scene {m.scene!r} ({m.engine}, {m.completion})"


def clear_run(path, extra: tuple[str, ...] = ()) -> None:
    """Delete a previous run's files (:data:`ARTIFACTS` and the patterns ``extra``: the
    engines' own files) from ``path``."""
    import shutil
    p = Path(path)
    for pattern in (*ARTIFACTS, *extra):
        for f in p.glob(pattern):
            if f.is_dir() and not f.is_symlink():
                shutil.rmtree(f)
            else:
                f.unlink(missing_ok=True)


def claim(out, mode: str = "replace", artifacts: tuple[str, ...] = ()) -> Path:
    """Make ``out`` ready for a new run.

    ``mode``: ``"refuse"`` -- a directory that is not empty is an error (the command line's
    default: no silent loss); ``"force"`` -- the previous run's files are deleted first, but a
    non-empty directory that holds no run is refused (``--force`` never deletes files it did
    not write); ``"replace"`` (the Python API's default) -- as "force", except that a
    non-empty directory holding no run is simply written into.  A directory whose run is
    still going (a live ``run.lock``) is always refused.  ``artifacts``: the file patterns
    the engines write besides :data:`ARTIFACTS` (cleared with them)."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise RunDirError(f"--out = {str(out)!r}: is a file, not a directory")
    if not out.exists():
        out.mkdir(parents=True)
        return out
    lock = read_lock(out)
    if lock is not None and lock_alive(lock):
        raise RunDirError(f"--out = {str(out)!r}: a run is still going there (pid "
                          f"{lock.get('pid')} on {lock.get('host')}); wait for it or stop it")
    entries = [e for e in out.iterdir()]
    if not entries:
        return out
    if mode == "refuse":
        what = describe(out) if is_run_dir(out) else f"{len(entries)} files of no run"
        raise RunDirError(f"--out = {str(out)!r}: the directory is not empty (it holds {what}); "
                          "give --force to replace that run, --resume to continue or extend "
                          "it, or another --out")
    if is_run_dir(out):
        clear_run(out, artifacts)
    elif mode == "force":
        raise RunDirError(f"--out = {str(out)!r}: the directory is not empty and holds no run; "
                          "--force only replaces a run directory (choose an empty or new one)")
    return out
