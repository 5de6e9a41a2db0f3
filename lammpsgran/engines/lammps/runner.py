"""Run a deck through real LAMMPS: in-process via the ``lammps`` module, or under ``mpiexec``.

In-process, the deck runs exactly as written except for one added ``fix external
pf/callback`` that applies a zero force and calls back every ~1% of the run (at least 1000
steps) to drive the progress bar (:func:`progress_callback`); adding ``0.0`` to a force changes no bit, so the trajectory is the one the plain
``lmp -in in.lammps`` gives.  (Running in chunks of ``run N`` would not: every new ``run``
recomputes forces in its setup with full-step velocities and skips a history update.)

With ``nprocs > 1`` the same deck runs as ``mpiexec -n N lmp -in in.lammps`` from the
``mpich`` and ``lammps`` wheels; progress comes from LAMMPS's thermo lines.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import time
from contextlib import contextmanager
from pathlib import Path

from lammpsgran.engines.base import Engine, RunResult
from lammpsgran.engines.lammps.deck import split_run
from lammpsgran.engines.lammps import mpi


class LammpsError(RuntimeError):
    """LAMMPS stopped with an error; ``str(exc)`` carries LAMMPS's own message."""


class UnstableRun(RuntimeError):
    """The run went unstable (lost atoms, NaN, exploding energy); files written are kept."""

    def __init__(self, message: str, step: int | None = None):
        self.step = step
        super().__init__(message)


@contextmanager
def _cwd(path: Path):
    old = os.getcwd()
    os.chdir(path)
    try:
        yield
    finally:
        os.chdir(old)


_LOST = re.compile(r"lost atoms", re.I)


def _classify(message: str, step: int | None) -> Exception:
    # LAMMPS appends a line pointing at its docs; keep the message itself
    message = " ".join(l for l in message.splitlines() if "For more information see" not in l)
    if _LOST.search(message):
        return UnstableRun(f"disks left the simulation box (LAMMPS: {message.strip()}); a "
                           "timestep too large or a wall with gaps lets them escape", step)
    if "nan" in message.lower() or "out of range" in message.lower():
        return UnstableRun(f"LAMMPS: {message.strip()}", step)
    return LammpsError(message.strip())


_LOOP = re.compile(r"^Loop time of (\S+) on (\d+) procs for (\d+) steps with (\d+) atoms", re.M)


def loop_timing(log: Path) -> dict:
    """LAMMPS's own ``Loop time of T on P procs for S steps`` from ``log.lammps`` (the last
    run), or {} if the log has none (a run that stopped early)."""
    try:
        text = Path(log).read_text(errors="replace")
    except OSError:
        return {}
    found = _LOOP.findall(text)
    if not found:
        return {}
    t, procs, steps, atoms = found[-1]
    return {"loop_time": float(t), "loop_procs": int(procs), "loop_steps": int(steps)}


def _split_timings(out: dict, wall: float, log: Path) -> dict:
    """Add LAMMPS's loop time and ``setup_time`` = the rest of the LAMMPS wall time (start,
    read_data, the run's setup: first neighbour lists and forces, and finishing)."""
    out.update(loop_timing(log))
    out["lammps_wall_time"] = wall
    if "loop_time" in out:
        out["setup_time"] = max(0.0, wall - out["loop_time"])
    return out


def progress_callback(progress):
    """The ``fix external pf/callback`` hook: zero external force, then report the step.
    Kept small and on its own: it runs inside LAMMPS's time loop."""
    def callback(_caller, step, nlocal, _tag, _x, fext):
        fext[:] = 0.0
        if progress is not None:
            progress(int(step))
    return callback


def run_inprocess(deck: str, rundir: Path, steps: int, progress=None) -> dict:
    """Run ``deck`` in ``rundir``; returns timings.  Raises :class:`UnstableRun` or
    :class:`LammpsError`; every file LAMMPS wrote up to then stays."""
    lammps = mpi.import_lammps()
    head, tail = split_run(deck)
    rundir = Path(rundir).resolve()
    t0 = time.perf_counter()
    lmp = lammps.lammps(cmdargs=["-log", str(rundir / "log.lammps"), "-screen", "none",
                                 "-nocite"])
    out: dict = {}
    try:
        with _cwd(rundir):
            try:
                lmp.commands_string(head)
            except Exception as exc:  # LAMMPS raises plain Exception with its message
                raise _classify(str(exc), 0) from None
            # ~100 progress updates.  The fix's second number is how often it adds its
            # (zero) forces to every atom: every step that loop cost 5% of the loop time on
            # couette; adding them only when the callback runs makes the hook cost nothing
            # measurable (bench/bench_lammps.py), and adding 0.0 changes no bit either way.
            every = max(1000, steps // 100)
            lmp.command(f"fix lammpsgran_progress all external pf/callback {every} {every}")
            lmp.set_fix_external_callback("lammpsgran_progress", progress_callback(progress),
                                          None)
            t1 = time.perf_counter()
            try:
                lmp.commands_string(tail)
            except Exception as exc:
                raise _classify(str(exc), int(lmp.extract_global("ntimestep"))) from None
            t2 = time.perf_counter()
            done = int(lmp.extract_global("ntimestep"))
            out = {"setup_time": t1 - t0, "run_time": t2 - t1, "steps_done": done,
                   "natoms": int(lmp.get_natoms()), "lammps_version": str(lmp.version())}
            if done < steps:
                raise UnstableRun(f"kinetic energy exploded or became NaN at step {done} "
                                  "(fix halt stopped the run)", done)
    finally:
        lmp.close()
    return _split_timings(out, time.perf_counter() - t0, rundir / "log.lammps")


def lmp_command() -> list[str]:
    """The wheel's ``lmp`` launcher (a console script beside this Python)."""
    cand = Path(sys.executable).with_name("lmp")
    if cand.exists():
        return [str(cand)]
    found = shutil.which("lmp")
    if found:
        return [found]
    return [sys.executable, "-c", "from lammps.executable import lmp; lmp()"]


def mpiexec_command() -> str:
    cand = Path(sys.executable).with_name("mpiexec")
    if cand.exists():
        return str(cand)
    found = shutil.which("mpiexec")
    if not found:
        raise LammpsError("mpiexec not found: install the 'mpich' wheel (pip install mpich)")
    return found


_THERMO = re.compile(r"^\s*(\d+)\s+\S+\s+\S+\s+\S+\s+\S+\s+\d+\s*$")


def run_subprocess(deck_path: Path, rundir: Path, steps: int, nprocs: int = 1,
                   progress=None) -> dict:
    """``mpiexec -n nprocs lmp -in in.lammps`` in ``rundir`` (``nprocs = 0``: plain ``lmp``)."""
    cmd = lmp_command() + ["-in", Path(deck_path).name, "-log", "log.lammps", "-nocite"]
    if nprocs >= 1:
        cmd = [mpiexec_command(), "-n", str(nprocs)] + cmd
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, cwd=rundir, env=mpi.child_env(), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, bufsize=1)
    last, errors, halted = 0, [], None
    assert proc.stdout is not None
    for line in proc.stdout:
        m = _THERMO.match(line)
        if m:
            last = int(m.group(1))
            if progress is not None:
                progress(last)
        if "ERROR" in line:
            errors.append(line.strip())
        if "Fix halt condition" in line:
            halted = line.strip()
    rc = proc.wait()
    wall = time.perf_counter() - t0
    if errors or rc != 0:
        raise _classify(" ".join(errors) or f"lmp exited with status {rc}", last)
    if halted:
        raise UnstableRun(f"kinetic energy exploded or became NaN ({halted})", last)
    return _split_timings({"run_time": wall, "setup_time": 0.0, "steps_done": last,
                           "command": " ".join(cmd)}, wall, Path(rundir) / "log.lammps")


def _result(fn) -> RunResult:
    """Run ``fn() -> timings`` and turn LAMMPS's outcomes into a :class:`RunResult`."""
    try:
        timings = fn()
    except UnstableRun as exc:
        return RunResult("unstable", str(exc), exc.step, {"steps_done": exc.step})
    except LammpsError as exc:
        return RunResult("error", str(exc))
    versions = {"lammps": timings.pop("lammps_version")} if "lammps_version" in timings else {}
    return RunResult("ok", "", timings.get("steps_done"), timings, versions)


class LammpsInProcess(Engine):
    """The deck through the ``lammps`` Python module in this process (one rank)."""

    name = "lammps"
    nprocs = 1

    def run(self, plan, rundir: Path, progress=None) -> RunResult:
        deck = (Path(rundir) / "in.lammps").read_text()
        return _result(lambda: run_inprocess(deck, rundir, plan.steps, progress=progress))


class LammpsMPI(Engine):
    """``mpiexec -n N lmp -in in.lammps`` from the ``mpich`` and ``lammps`` wheels."""

    name = "lammps"

    def __init__(self, nprocs: int):
        if nprocs < 1:
            raise ValueError(f"--np = {nprocs}: must be a whole number >= 1")
        self.nprocs = int(nprocs)

    def run(self, plan, rundir: Path, progress=None) -> RunResult:
        rundir = Path(rundir)
        return _result(lambda: run_subprocess(rundir / "in.lammps", rundir, plan.steps,
                                              self.nprocs, progress=progress))
