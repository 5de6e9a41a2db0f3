"""Run a deck through real LAMMPS: in-process via the ``lammps`` module, or under ``mpiexec``.

In-process, the deck runs as written plus: one ``fix external pf/callback`` that applies a zero
force and calls back every ~1% of the run (at least 1000 steps) to drive the progress bar
(adding ``0.0`` to a force changes no bit), a ``fix halt`` on an internal variable the callback raises when SIGINT
or SIGTERM arrived (:data:`~lammpsgran.engines.base.STOP`; the run ends at that step), and the
checkpoint commands (``restart`` + a forces dump, :mod:`.checkpoint`).  A restart step is always
a re-neighbouring step in LAMMPS (``Neighbor::decide``), which changes the order of force sums:
with periodic checkpoints the trajectory equals plain ``lmp -in in.lammps`` to rounding from the
first checkpoint on; without them (``run.checkpoint_every = 0``, or under "auto" a run shorter
than 20,000 steps) bit for bit.  (Running in chunks of ``run N`` would not even be that: every
new ``run`` recomputes forces in its setup with full-step velocities and skips a history
update; :mod:`.checkpoint` says how a resume avoids it.)

With ``nprocs > 1`` the same deck runs as ``mpiexec -n N lmp -in in.lammps`` from the
``mpich`` and ``lammps`` wheels (through ``checkpoint/driver.lammps`` when it checkpoints or
resumes); progress comes from LAMMPS's thermo lines; a stop request is forwarded to mpiexec's
process group.
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
import time
from contextlib import contextmanager
from pathlib import Path

from lammpsgran.engines.base import STOP, Engine, RunResult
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
    if "Non-numeric variable value" in message:
        # a thermo energy evaluated to inf or NaN: the state blew up between two checks
        return UnstableRun(f"the energies became infinite or NaN (LAMMPS: {message.strip()}); "
                           "the timestep is far too large", step)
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


_SETTLED = re.compile(r"^settled: .* in (\S+) s wall time", re.M)


def settle_timing(log: Path) -> float | None:
    """The settling stage's wall time [s] (its chunks' loops and setups), as the deck prints
    it into ``log.lammps`` after the stage, or None when the log has none."""
    try:
        found = _SETTLED.findall(Path(log).read_text(errors="replace"))
    except OSError:
        return None
    return float(found[-1]) if found else None


def _split_timings(out: dict, wall: float, log: Path, settled: bool = True) -> dict:
    """Add LAMMPS's loop time, ``settle_time`` (the settling stage's wall time, when the deck
    has one and this process ran it: ``settled`` is false for a resume, which skips the
    stage) and ``setup_time`` = the rest of the LAMMPS wall time (start, read_data, the run's
    setup: first neighbour lists and forces, and finishing)."""
    out.update(loop_timing(log))
    out["lammps_wall_time"] = wall
    settle = settle_timing(log) if settled else None
    if settle is not None and settle <= wall:
        out["settle_time"] = settle
    if "loop_time" in out:
        out["setup_time"] = max(0.0, wall - out["loop_time"] - out.get("settle_time", 0.0))
    return out


def progress_callback(progress, lmp=None):
    """The ``fix external pf/callback`` hook: zero external force, pass a stop request on to
    ``lmp``'s fix halt (:func:`_stop_commands`), then report the step.  Kept small and on its
    own: it runs inside LAMMPS's time loop."""
    def callback(_caller, step, nlocal, _tag, _x, fext):
        fext[:] = 0.0
        if lmp is not None and STOP.signum is not None:
            lmp.set_internal_variable(STOP_VARIABLE, 1.0)
        if progress is not None:
            progress(int(step))
    return callback


class Interrupted(RuntimeError):
    """The run stopped on SIGINT/SIGTERM at ``step`` (files flushed, manifest says so)."""

    def __init__(self, step: int):
        self.step = step
        super().__init__(f"stopped by {STOP.name} at step {step}")


STOP_VARIABLE = "lammpsgran_stop"


def _stop_commands(every: int) -> str:
    # The signal handler only flags the request (STOP); the progress callback, the one place
    # Python runs during `run`, raises this internal variable, and fix halt ends the run at the
    # end of that same step (callback and halt both fire on multiples of `every`).
    return (f"variable        {STOP_VARIABLE} internal 0\n"
            f"fix             {STOP_VARIABLE} all halt {every} v_{STOP_VARIABLE} > 0.5 "
            "error soft message no\n")


def _history_instance(lammps, restart: Path, deck: str | None = None) -> int:
    """The pair-style instance number the next LAMMPS object's restored pair style gets (a
    probe reads the restart once; it also proves the file complete).  ``deck``: the run's
    deck, whose commands before the box (``plugin load`` of a pair style the restart names,
    :func:`~lammpsgran.engines.lammps.checkpoint.before_box_lines`) the probe runs first;
    without them a plugin law's restart reads as unknown and every checkpoint of it looked
    unusable, so a resume started again from step 0."""
    from lammpsgran.engines.lammps.checkpoint import before_box_lines
    restart = Path(restart).resolve()      # before the chdir: a relative RUNDIR stays right
    probe = lammps.lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
    try:
        try:
            with _cwd(restart.parent.parent):   # the run directory (a deck's relative paths)
                for line in before_box_lines(deck or ""):
                    probe.command(line)
                probe.command(f"read_restart {restart}")
        except Exception as exc:   # LAMMPS raises plain Exception with its message
            raise LammpsError(f"checkpoint {restart.name} cannot be read: {exc}") from None
        dummies = [f for f in probe.available_ids("fix") if f.startswith("NEIGH_HISTORY_HH_DUMMY")]
        return int(dummies[0][len("NEIGH_HISTORY_HH_DUMMY"):]) + 1 if dummies else -1
    finally:
        probe.close()


def _restore_forces(lmp, forces) -> None:
    """Put a checkpoint's forces (and torques) into LAMMPS's per-atom arrays, by atom id."""
    n = int(lmp.extract_global("nlocal"))
    tag = lmp.numpy.extract_atom("id")[:n]
    lmp.numpy.extract_atom("f")[:n] = forces[tag, 0:3]
    if forces.shape[1] > 3:
        lmp.numpy.extract_atom("torque")[:n] = forces[tag, 3:6]


def run_inprocess(deck: str, rundir: Path, steps: int, progress=None, *,
                  checkpoint_every: int = 0, final_checkpoint: bool = False,
                  resume_from=None) -> dict:
    """Run ``deck`` in ``rundir``; returns timings.  Raises :class:`UnstableRun`,
    :class:`Interrupted` or :class:`LammpsError`; every file LAMMPS wrote up to then stays.

    ``checkpoint_every`` > 0 adds restart checkpoints; ``final_checkpoint`` saves the end
    state; ``resume_from`` (a LAMMPS :class:`~lammpsgran.rundir.checkpoint.Checkpoint`)
    continues from it bit for bit (:mod:`lammpsgran.engines.lammps.checkpoint`)."""
    from lammpsgran.engines.lammps import checkpoint as ck
    lammps = mpi.import_lammps()
    head, tail = split_run(deck)
    rundir = Path(rundir).resolve()
    (rundir / ck.CHECKPOINT_DIR).mkdir(exist_ok=True)
    t0 = time.perf_counter()
    start = 0
    if resume_from is not None:
        start = resume_from.step
        restart, forces_file = resume_from.files
        instance = _history_instance(lammps, restart, deck)
        raw = restart.read_bytes()
        if ck.history_instances(raw) and instance >= 0:
            raw = ck.retarget_history(raw, instance)
        staged = rundir / ck.CHECKPOINT_DIR / "resume.restart"
        staged.write_bytes(raw)
        forces = ck.read_forces(forces_file)
        head, tail = ck.resume_decks(deck, f"{ck.CHECKPOINT_DIR}/{staged.name}", start, steps)
    log = ["-log", "none"] if resume_from is not None else ["-log", str(rundir / "log.lammps")]
    lmp = lammps.lammps(cmdargs=log + ["-screen", "none", "-nocite"])
    out: dict = {}
    try:
        with _cwd(rundir):
            if resume_from is not None:
                lmp.command("log log.lammps append")
            try:
                lmp.commands_string(head)
            except Exception as exc:  # LAMMPS raises plain Exception with its message
                raise _classify(str(exc), start) from None
            if STOP.requested:
                raise Interrupted(start)
            # ~100 progress updates.  The fix's second number is how often it adds its
            # (zero) forces to every atom: every step that loop cost 5% of the loop time on
            # couette; adding them only when the callback runs makes the hook cost nothing
            # measurable (bench/bench_lammps.py), and adding 0.0 changes no bit either way.
            # The stop request is checked there too: fix halt below looks on the same steps.
            every = max(1000, steps // 100)
            lmp.commands_string(ck.periodic_commands(deck, checkpoint_every,
                                                     start + 1 if start else None))
            lmp.commands_string(_stop_commands(every))
            lmp.command(f"fix lammpsgran_progress all external pf/callback {every} {every}")
            lmp.set_fix_external_callback("lammpsgran_progress",
                                          progress_callback(progress, lmp), None)
            if resume_from is not None:
                setup_pair = ck.frictionless_setup_pair(deck)
                try:
                    for command in setup_pair:
                        lmp.command(command)
                    lmp.command("run 0 post no")
                    _restore_forces(lmp, forces)
                    if setup_pair:
                        lmp.commands_string("\n".join(ck.pair_lines(deck)))
                        # the real pair coefficients need LAMMPS's init before the run
                        # continues without a setup (pair granular derives its models'
                        # constants there): a scratch write_restart runs it
                        lmp.command(ck.reinit_command())
                        (rundir / ck.REINIT_SCRATCH).unlink(missing_ok=True)
                except Exception as exc:
                    raise _classify(str(exc), start) from None
                tail = tail.replace(" upto", " upto pre no", 1)
            t1 = time.perf_counter()
            try:
                lmp.commands_string(tail)
            except Exception as exc:
                raise _classify(str(exc), int(lmp.extract_global("ntimestep"))) from None
            t2 = time.perf_counter()
            done = int(lmp.extract_global("ntimestep"))
            out = {"setup_time": t1 - t0, "run_time": t2 - t1, "steps_done": done,
                   "natoms": int(lmp.get_natoms()), "lammps_version": str(lmp.version())}
            if done < steps and STOP.requested:
                raise Interrupted(done)
            if done < steps:
                raise UnstableRun(f"kinetic energy exploded or became NaN at step {done} "
                                  "(fix halt stopped the run)", done)
            if final_checkpoint:
                lmp.commands_string(ck.final_commands(deck))
    finally:
        lmp.close()
    return _split_timings(out, time.perf_counter() - t0, rundir / "log.lammps",
                          settled=resume_from is None)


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
    """The ``mpiexec`` of the ``mpich`` wheel (beside this Python), else the first on
    ``PATH``; raises :class:`LammpsError` when there is none."""
    cand = Path(sys.executable).with_name("mpiexec")
    if cand.exists():
        return str(cand)
    found = shutil.which("mpiexec")
    if not found:
        raise LammpsError("mpiexec not found: install the 'mpich' wheel (pip install mpich)")
    return found


_THERMO = re.compile(r"^\s*(\d+)\s+\S+\s+\S+\s+\S+\s+\S+\s+\d+\s*$")


def _die_with_parent() -> None:
    """In the child, before exec: get SIGTERM if the Python parent dies (even by SIGKILL), so
    an MPI job never outlives the run that started it (Linux prctl PR_SET_PDEATHSIG)."""
    try:
        import ctypes
        ctypes.CDLL("libc.so.6").prctl(1, signal.SIGTERM)
    except (OSError, AttributeError):
        pass


def run_subprocess(deck_path: Path, rundir: Path, steps: int, nprocs: int = 1,
                   progress=None, *, checkpoint_every: int = 0, final_checkpoint: bool = False,
                   resume_from=None) -> dict:
    """``mpiexec -n nprocs lmp -in in.lammps`` in ``rundir`` (``nprocs = 0``: plain ``lmp``).

    With checkpoints or ``resume_from`` the deck runs through a driver,
    ``checkpoint/driver.lammps`` (the deck with the checkpoint commands, or its resume form);
    ``in.lammps`` itself stays the plain deck.  mpiexec runs in its own process group: SIGINT
    and SIGTERM reach it through :data:`~lammpsgran.engines.base.STOP` (forwarded to the
    group), and it gets SIGTERM if this process dies."""
    from lammpsgran.engines.lammps import checkpoint as ck
    rundir = Path(rundir)
    deck_path = Path(deck_path)
    log = ["-log", "log.lammps"]
    if checkpoint_every or final_checkpoint or resume_from is not None:
        deck = deck_path.read_text()
        head, tail = split_run(deck)
        (rundir / ck.CHECKPOINT_DIR).mkdir(exist_ok=True)
        start = None
        middle = ""
        if resume_from is not None:
            # no Python inside plain lmp to write the forces back: the setup is made to see
            # the half-step velocities instead (checkpoint.half_step_setup)
            start = resume_from.step
            raw = resume_from.files[0].read_bytes()
            if ck.history_instances(raw):
                raw = ck.retarget_history(raw, 0)   # a fresh lmp's first pair style is 0
            staged = rundir / ck.CHECKPOINT_DIR / "resume.restart"
            staged.write_bytes(raw)
            head, tail = ck.resume_decks(deck, f"{ck.CHECKPOINT_DIR}/{staged.name}", start,
                                         steps)
            head = "log log.lammps append\n" + head
            log = ["-log", "none"]
            before, after = ck.half_step_setup(deck, ck.read_forces(resume_from.files[1]),
                                               start, rundir / ck.CHECKPOINT_DIR)
            middle = before + "run             0 post no\n" + after
            tail = tail.replace(" upto", " upto pre no", 1)
        driver = (head + ck.periodic_commands(deck, checkpoint_every, start + 1 if start else None)
                  + middle + tail + (ck.final_commands(deck) if final_checkpoint else ""))
        deck_path = rundir / ck.CHECKPOINT_DIR / "driver.lammps"
        deck_path.write_text(driver)
    in_arg = os.path.relpath(deck_path.resolve(), rundir.resolve())
    cmd = lmp_command() + ["-in", in_arg] + log + ["-nocite"]
    if nprocs >= 1:
        cmd = [mpiexec_command(), "-n", str(nprocs)] + cmd
    if STOP.requested:
        raise Interrupted(resume_from.step if resume_from is not None else 0)
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, cwd=rundir, env=mpi.child_env(), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, bufsize=1,
                            start_new_session=True, preexec_fn=_die_with_parent)

    def forward(signum: int) -> None:
        try:
            os.killpg(proc.pid, signum)
        except ProcessLookupError:
            pass

    STOP.forward.append(forward)
    last, errors, halted = (resume_from.step if resume_from is not None else 0), [], None
    try:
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
    except BaseException:
        forward(signal.SIGTERM)
        proc.wait()
        raise
    finally:
        if forward in STOP.forward:
            STOP.forward.remove(forward)
    wall = time.perf_counter() - t0
    if STOP.requested:
        raise Interrupted(last)
    if errors or rc != 0:
        raise _classify(" ".join(errors) or f"lmp exited with status {rc}", last)
    if halted:
        raise UnstableRun(f"kinetic energy exploded or became NaN ({halted})", last)
    return _split_timings({"run_time": wall, "setup_time": 0.0, "steps_done": last,
                           "command": " ".join(cmd)}, wall, Path(rundir) / "log.lammps",
                          settled=resume_from is None)


def _result(fn) -> RunResult:
    """Run ``fn() -> timings`` and turn LAMMPS's outcomes into a :class:`RunResult`."""
    try:
        timings = fn()
    except Interrupted as exc:
        return RunResult("interrupted", str(exc), exc.step, {"steps_done": exc.step})
    except UnstableRun as exc:
        return RunResult("unstable", str(exc), exc.step, {"steps_done": exc.step})
    except LammpsError as exc:
        return RunResult("error", str(exc))
    versions = {"lammps": timings.pop("lammps_version")} if "lammps_version" in timings else {}
    return RunResult("ok", "", timings.get("steps_done"), timings, versions)


def _lammps_checkpoint_ok(checkpoint) -> bool:
    from lammpsgran.engines.lammps.checkpoint import read_forces
    restart, forces = checkpoint.files
    deck = Path(restart).resolve().parent.parent / "in.lammps"    # the run's own deck
    try:
        read_forces(forces)
        _history_instance(mpi.import_lammps(), restart,
                          deck.read_text() if deck.is_file() else None)
    except (OSError, ValueError, LammpsError):
        return False
    return True


class LammpsEngine(Engine):
    """LAMMPS's capabilities, shared by its in-process and ``mpiexec`` runners below."""

    name = "lammps"
    label = "LAMMPS"
    mpi = True
    checkpoint_parts = ("restart", "forces")
    artifacts = ("in.lammps", "atoms.data", "log.lammps")
    loads_plugins = True
    thermo_final_newline = False

    @classmethod
    def runs(cls, integrator: str) -> bool:
        """The integrators LAMMPS has a fix for
        (:data:`lammpsgran.engines.lammps.deck.NATIVE_INTEGRATORS`: velocity Verlet, ``fix nve/sphere``)."""
        from lammpsgran import integrators
        from lammpsgran.engines.lammps.deck import NATIVE_INTEGRATORS
        return integrators.integrator(integrator) in NATIVE_INTEGRATORS

    @classmethod
    def write_inputs(cls, plan, rundir: Path) -> list[str]:
        """The deck ``in.lammps`` and the ``atoms.data`` it reads (atoms and initial
        velocities): ``mpirun lmp -in in.lammps`` runs them as they stand."""
        from lammpsgran.engines.lammps.deck import DATA_FILE, DECK, render, write_atoms_data
        rundir = Path(rundir)
        (rundir / DECK).write_text(render(plan))
        write_atoms_data(plan, rundir / DATA_FILE)
        return [DECK, DATA_FILE]

    @classmethod
    def laws_run(cls, plan) -> tuple:
        """The plan's laws, or the stock stand-in where the plugin style they need cannot be
        built (ciamarra: its gran/hooke mapping;
        :func:`lammpsgran.engines.lammps.deck.laws_run`)."""
        from lammpsgran.engines.lammps.deck import laws_run
        return laws_run(plan)

    @classmethod
    def runs_law(cls, law) -> bool:
        from lammpsgran.engines.lammps.styles import runs_in_lammps
        return runs_in_lammps(law)

    @classmethod
    def check_law(cls, law) -> None:
        from lammpsgran.engines.lammps.styles import style_of
        style_of(law)

    @classmethod
    def make(cls, nprocs: int = 1) -> Engine:
        return LammpsInProcess() if nprocs == 1 else LammpsMPI(nprocs)


class LammpsInProcess(LammpsEngine):
    """The deck through the ``lammps`` Python module in this process (one rank)."""

    name = "lammps"
    nprocs = 1

    def can_resume(self, checkpoint) -> bool:
        return _lammps_checkpoint_ok(checkpoint)

    def run(self, plan, rundir: Path, progress=None) -> RunResult:
        deck = (Path(rundir) / "in.lammps").read_text()
        return _result(lambda: run_inprocess(
            deck, rundir, plan.steps, progress=progress, checkpoint_every=self.checkpoint_every,
            final_checkpoint=self.write_final_checkpoint, resume_from=self.resume_from))


class LammpsMPI(LammpsEngine):
    """``mpiexec -n N lmp -in in.lammps`` from the ``mpich`` and ``lammps`` wheels."""

    name = "lammps"

    def __init__(self, nprocs: int):
        if nprocs < 1:
            raise ValueError(f"--np = {nprocs}: must be a whole number >= 1")
        self.nprocs = int(nprocs)

    def can_resume(self, checkpoint) -> bool:
        return _lammps_checkpoint_ok(checkpoint)

    def run(self, plan, rundir: Path, progress=None) -> RunResult:
        rundir = Path(rundir)
        return _result(lambda: run_subprocess(
            rundir / "in.lammps", rundir, plan.steps, self.nprocs, progress=progress,
            checkpoint_every=self.checkpoint_every,
            final_checkpoint=self.write_final_checkpoint, resume_from=self.resume_from))
