"""``simulate``: run a System with the NumPy engine and write a run directory.

The files are the ones the LAMMPS deck writes (:mod:`lammpsgran.rundir`), at steps 0,
``dump_every``, ``2 dump_every`` ... :

* ``traj.dump`` -- positions, velocities, spins and the forces of the last force evaluation
  (after ``fix gravity`` and ``fix freeze``: wall disks show zero force).
* ``contacts.dump`` -- LAMMPS's ``compute pair/local dist force fx fy p1 p2`` evaluates each
  pair through the pair style's ``single()`` *at dump time*, i.e. with the full-step
  velocities after ``final_integrate`` and the stored history, not with the mid-step
  velocities the dynamics used.  We do the same: the law is evaluated again with
  ``update_history="single"`` (history not advanced; kept only where LAMMPS's ``single()``
  writes it: pair granular's Coulomb rescale, see ``ContactLaw.dump_writes_history``), and
  the tangential columns
  are ``single()``'s ``svector[0..1]`` (``p1``, ``p2``: the tangential force on id1).
* ``thermo.csv`` -- kinetic energy of free disks (translational ``m v^2/2``, rotational
  ``m r^2 omega^2 / 4``), and the potential energy: LJ pair energy (unshifted) plus the
  gravitational ``-sum m g . x`` of free disks.  The gran styles tally no spring energy.
"""

from __future__ import annotations

import ctypes
import math
import os
import time
from pathlib import Path

import numpy as np

from lammpsgran import integrators
from lammpsgran.rundir import format as rd
from lammpsgran.engines.base import Engine, RunResult
from lammpsgran.laws import ContactLaw
from lammpsgran.setup.system import System, atom_types
from lammpsgran.engines.numpy import integrate
from lammpsgran.engines.numpy.integrate import Model, State


_TUNED = False


def tune_allocator() -> None:
    """Keep freed per-contact temporaries in the heap instead of returning them to the OS.

    Every step allocates a few dozen (M,) arrays.  Above 128 KB glibc's malloc serves them
    with mmap, or trims the heap after they are freed, so each step page-faults them in
    afresh; measured here that makes a chain of array operations on 30,000 contacts 3.5x
    slower.  Raising the mmap and trim thresholds (process-wide, glibc only; set
    ``LAMMPSGRAN_NO_MALLOPT=1`` to skip) removes the cost.  It changes no result.
    """
    global _TUNED
    if _TUNED or os.environ.get("LAMMPSGRAN_NO_MALLOPT"):
        return
    _TUNED = True
    try:
        libc = ctypes.CDLL("libc.so.6")
        libc.mallopt(-1, 1 << 30)   # M_TRIM_THRESHOLD
        libc.mallopt(-3, 1 << 25)   # M_MMAP_THRESHOLD (32 MB, glibc's maximum)
    except (OSError, AttributeError):
        pass


def contact_rows(state: State, model: Model, law: ContactLaw | None = None):
    """Per-contact rows as ``compute pair/local`` reports them at this instant.

    Returns ``(id1, id2, dist, fn, fn_vec (M, 2), ft_vec (M, 2))`` with ``id1 < id2``
    (System ids, 1-based), forces on id1.
    """
    # "single": as compute pair/local evaluates a pair in LAMMPS (pair granular's laws keep
    # the Coulomb rescale of a sliding contact's history then, which the next step sees)
    t = integrate.pair_terms(state, model, update_history="single", law=law)
    dist = np.sqrt(t.rsq)
    fn = dist * t.ccel
    fnv = np.column_stack([t.dx * t.ccel, t.dy * t.ccel])
    ftv = np.column_stack([t.fs1, t.fs2])
    a = model.perm[t.i] + 1
    b = model.perm[t.j] + 1
    swap = a > b
    fnv[swap] *= -1.0
    ftv[swap] *= -1.0
    id1, id2 = np.where(swap, b, a), np.where(swap, a, b)
    order = np.lexsort((id2, id1))
    return id1[order], id2[order], dist[order], fn[order], fnv[order], ftv[order]


def energies(state: State, model: Model) -> tuple[float, float, float]:
    """``(ke_trans, ke_rot, pe)`` [J] as in thermo.csv (free disks only)."""
    nf = model.n_free
    m = model.mass[:nf]
    v = state.v[:, :nf]
    ke_t = 0.5 * float(np.sum(m * (v[0] * v[0] + v[1] * v[1])))
    ke_r = 0.0
    if model.touching:
        r = model.radius[:nf]
        w = state.omega[:nf]
        ke_r = 0.25 * float(np.sum(m * r * r * w * w))
    gx, gy = model.gacc
    pe_g = -float(np.sum(m * (gx * state.x[0, :nf] + gy * state.x[1, :nf])))
    pe = (state.pair_energy if not model.touching else 0.0) + pe_g
    return ke_t, ke_r, pe


class _Writer:
    def __init__(self, rundir: Path, system: System, model: Model, dump=None,
                 append: bool = False):
        self.dump = rd.DumpWriter(rundir, dump, append=append)   # run.dump: columns, digits, gzip
        self.thermo = rd.ThermoWriter(rundir, append=append)
        types, _ = atom_types(system)
        self.inv = np.argsort(model.perm)        # System index -> internal index
        self.ids = np.arange(1, system.n + 1)
        self.types = types
        self.box = system.box
        self.model = model

    def frame(self, state: State) -> None:
        m, k = self.model, self.inv
        self.dump.frame(state.step, self.box, self.ids, self.types, state.x[:, k].T,
                        state.v[:, k].T, state.omega[k], m.radius[k], m.mass[k], state.f[:, k].T)
        self.dump.contact_frame(state.step, self.box, *contact_rows(state, m))
        self.thermo.row(state.step, state.step * m.dt, *energies(state, m))
        self.dump.flush()
        self.thermo.fh.flush()

    def close(self) -> None:
        self.dump.close()
        self.thermo.close()


# --------------------------------------------------------------------------- checkpoints
# The whole dynamic state, so that a resumed run takes exactly the steps the uninterrupted one
# takes: forces and torques of the last evaluation (the next half-kick uses them), the
# positions of the last neighbour build (the rebuild test compares against them; rebuilding
# the list from them gives the same list, pair for pair) and the tangential history per pair.
_STATE_ARRAYS = ("x", "v", "omega", "f", "torque", "x_build", "shear")


SCHEME_PREFIX = "scheme."     # the integrator's own arrays in a checkpoint (its ``saved()``)


def save_state(state: State, path: Path, scheme=None) -> Path:
    """Write ``state`` (internal order), and ``scheme``'s own arrays (the integrator's
    ``saved()``), to ``path`` (.npz) atomically."""
    arrays = {k: getattr(state, k) for k in _STATE_ARRAYS if getattr(state, k) is not None}
    if scheme is not None:
        arrays.update({SCHEME_PREFIX + k: v for k, v in scheme.saved().items()})
    arrays["scalars"] = np.array([state.step, state.rebuilds], dtype=np.int64)
    arrays["pair_energy"] = np.array(state.pair_energy)
    if state.nlist is not None:
        arrays["nlist_key"] = state.nlist.key
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as fh:
        np.savez(fh, **arrays)
    os.replace(tmp, path)
    return path


def load_state(state: State, model: Model, path: Path) -> dict:
    """Fill ``state`` (made by ``make_model`` for the same System) from a checkpoint; returns
    the integrator's arrays saved with it (for its ``restore``)."""
    with np.load(path) as z:
        data = {k: z[k] for k in z.files}
    if data["x"].shape != state.x.shape:
        raise ValueError(f"{path}: {data['x'].shape[1]} disks, the plan has {state.x.shape[1]}")
    # the neighbour list is a function of the build positions: rebuild it from them
    state.x[...] = data["x_build"]
    state.nlist = None
    integrate.build_neighbors(state, model)
    if "nlist_key" in data and not np.array_equal(state.nlist.key, data["nlist_key"]):
        raise ValueError(f"{path}: the neighbour list does not rebuild identically")
    for k in ("x", "v", "omega", "f", "torque"):
        getattr(state, k)[...] = data[k]
    if "shear" in data:
        state.shear = data["shear"].copy()
    state.step, state.rebuilds = (int(v) for v in data["scalars"])
    state.drift_step = -1       # positions moved since the build: the bound starts afresh
    state.pair_energy = float(data["pair_energy"])
    return {k[len(SCHEME_PREFIX):]: v for k, v in data.items() if k.startswith(SCHEME_PREFIX)}


def _checkpoint(rundir: Path, state: State, scheme) -> None:
    from lammpsgran.rundir.checkpoint import directory
    d = directory(rundir)
    d.mkdir(exist_ok=True)
    save_state(state, d / f"state.{state.step}.npz", scheme)


def _problem(state: State, model: Model, energy_limit: float) -> str | None:
    """Why the run must stop (LAMMPS: lost atoms, NaN, fix halt on KE), or None."""
    nf = model.n_free
    x = state.x[:, :nf]
    if not (np.isfinite(x).all() and np.isfinite(state.v[:, :nf]).all()):
        return f"non-finite positions or velocities at step {state.step}"
    xlo, xhi, ylo, yhi = model.box
    out = (x[0] < xlo) | (x[0] >= xhi) | (x[1] < ylo) | (x[1] >= yhi)
    if out.any():
        return (f"lost atoms: {int(out.sum())} disk(s) left the box at step {state.step}; "
                f"try a smaller timestep")
    if math.isfinite(energy_limit):
        ke_t, _, _ = energies(state, model)    # the deck's fix halt watches c_ke_t
        if ke_t > energy_limit:
            return (f"kinetic energy {ke_t:.3e} J exceeds the limit {energy_limit:.3e} J "
                    f"at step {state.step}; try a smaller timestep")
    return None


def settle(state: State, model: Model, steps: int, every: int, energy_limit: float) -> str | None:
    """The deck's settling stage (``run.settle``; :func:`lammpsgran.plan.settle_plan`):
    ``steps / every`` chunks of ``every`` steps with the wheel still, each chunk a LAMMPS
    ``run`` (its setup: a fresh neighbour list and forces with the history not advanced),
    the free disks' velocities and spins zeroed after every chunk (``run N every M
    "velocity free set 0 0 0" "set group free omega 0 0 0"``).  Then, as the deck's
    ``reset_timestep 0`` and ``set group wheel vx ... vy ... omega ...``: step 0 again and
    the wheel's initial velocities back (``fix move`` is defined only now, so its time
    origin is the new step 0).  Returns why the stage had to stop, or None."""
    w = model.wheel
    rate = model.wheel_rate
    v_wheel, om_wheel = state.v[:, w].copy(), state.omega[w].copy()
    model.wheel_rate = 0.0          # still: place_wheel keeps x0, v = 0, spin 0
    state.v[:, w] = 0.0             # velocity wheel set 0 0 0; set group wheel omega 0 0 0
    state.omega[w] = 0.0
    nf = model.n_free
    problem = None
    try:
        for _ in range(steps // every):
            integrate.setup(state, model)
            for _ in range(every):
                integrate.step(state, model)
            problem = _problem(state, model, energy_limit)
            if problem is not None:
                return "settling stage: " + problem
            state.v[:, :nf] = 0.0
            if model.touching:
                state.omega[:nf] = 0.0
    finally:
        model.wheel_rate = rate
        state.step = 0
        state.v[:, w] = v_wheel
        state.omega[w] = om_wheel
    return problem


def make_scheme(integrator: str = integrators.DEFAULT):
    """A fresh integrator of this engine (``run.integrator = integrator``), handed the
    engine's operations (:mod:`lammpsgran.engines.numpy.integrate`); it may keep per-run
    state."""
    return integrators.integrator(integrator)(integrate)


def simulate(system: System, law: ContactLaw, *, gravity=(0.0, 0.0), dt: float, steps: int,
             dump_every: int, rundir: Path, progress=None, energy_limit: float = math.inf,
             skin: float | None = None, dump=None,
             integrator: str = integrators.DEFAULT, settle_steps: int = 0,
             settle_every: int = 0, checkpoint_every: int = 0,
             final_checkpoint: bool = False, resume_from: Path | None = None,
             stop=None, wall_law: ContactLaw | None = None) -> dict:
    """Integrate a copy of ``system`` for ``steps`` steps with ``integrator`` (a registered
    ``run.integrator``, :mod:`lammpsgran.integrators`: its step gets this engine's operations,
    :mod:`lammpsgran.engines.numpy.integrate`)
    and write the run directory.  ``wall_law``: the law of free-disk/wall-disk pairs
    (``[walls.contact]``; None: ``law`` for every pair).
    ``dump``: the scene's ``run.dump`` (columns, digits, compression; None: the default
    full dumps), written as the deck's dumps would be.  ``settle_steps`` in chunks of
    ``settle_every``: the settling stage before step 0 (:func:`settle`; nothing written).

    ``checkpoint_every`` > 0 saves the state every so many steps (``checkpoint/state.N.npz``),
    ``final_checkpoint`` at the end; ``resume_from`` (such a file; the outputs already cut back
    to its step) continues from it, appending to the dumps, bit for bit.  ``stop()`` returning
    true (checked between steps) ends the run after the current step with a checkpoint.

    Returns ``{"status": "ok"|"unstable"|"interrupted", "message", "steps_done", "wall_time"
    [s], "ns_per_atom_step", "neighbor_rebuilds", "skin" [m]}``.
    """
    rundir = Path(rundir)
    rundir.mkdir(parents=True, exist_ok=True)
    system = system.copy()
    dump_every = max(1, int(dump_every))
    scheme = make_scheme(integrator)
    model, state = integrate.make_model(system, law, dt, gravity, skin, wall_law)
    writer = _Writer(rundir, system, model, dump, append=resume_from is not None)
    check_every = max(1, min(dump_every, 100))
    progress_every = 200
    status, message = "ok", ""
    tune_allocator()
    t0 = time.perf_counter()
    t_loop = t0
    c_loop = time.process_time()
    start = 0
    settle_time = None
    try:
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            problem = None
            if resume_from is None:
                if settle_steps:
                    t_settle = time.perf_counter()
                    problem = settle(state, model, settle_steps, max(1, settle_every),
                                     energy_limit)
                    settle_time = time.perf_counter() - t_settle
                scheme.setup(state, model)
                writer.frame(state)
            else:
                scheme.restore(state, load_state(state, model, Path(resume_from)))
            start = state.step
            problem = problem or _problem(state, model, energy_limit)
            t_loop = time.perf_counter()
            c_loop = time.process_time()
            while problem is None and state.step < steps:
                if stop is not None and stop():
                    status, message = "interrupted", f"stopped at step {state.step}"
                    break
                want_e = (state.step + 1) % dump_every == 0 and not model.touching
                scheme.step(state, model, energy=want_e)
                if state.step % check_every == 0 or state.step == steps:
                    problem = _problem(state, model, energy_limit)
                    if problem is not None:
                        break
                if state.step % dump_every == 0:
                    writer.frame(state)
                if checkpoint_every and state.step % checkpoint_every == 0 \
                        and state.step < steps:
                    _checkpoint(rundir, state, scheme)
                if progress is not None and (state.step % progress_every == 0
                                             or state.step == steps):
                    progress(state.step)
            if problem is not None:
                status, message = "unstable", problem
            elif final_checkpoint or (status == "interrupted" and checkpoint_every):
                # the end state, or the interrupted one: a resume from either is exact too
                _checkpoint(rundir, state, scheme)
    finally:
        writer.close()
    t_end = time.perf_counter()
    cpu_loop = time.process_time() - c_loop
    wall, loop = t_end - t0, t_end - t_loop
    done = state.step
    out = {
        "status": status,
        "message": message or f"{done} steps done",
        "steps_done": int(done),
        "wall_time": wall,
        "setup_time": t_loop - t0 - (settle_time or 0.0),
        "run_time": loop,            # the step loop, with its dumps (as LAMMPS's Loop time)
        # the loop's CPU time: on a machine shared with other work the wall time also holds
        # the time this process waited for a core (LAMMPS prints the same as "% CPU use")
        "run_cpu_time": cpu_loop,
        "ns_per_atom_step": loop / max(1, (done - start) * system.n) * 1e9,
        "neighbor_rebuilds": int(state.rebuilds),
        "skin": model.skin,
        "integrator": scheme.name,
    }
    if settle_time is not None:   # its own figure, as the LAMMPS engine's settle.log gives it
        out["settle_time"] = settle_time
    return out


class NumpyEngine(Engine):
    """The NumPy reference engine behind the :class:`~lammpsgran.engines.base.Engine`
    interface: :func:`simulate` on the plan's System and law."""

    name = "numpy"
    label = "NumPy engine"
    nprocs = 1
    mpi = False
    checkpoint_parts = ("state",)

    @classmethod
    def runs(cls, integrator: str) -> bool:
        """Every registered integrator: each has its NumPy step."""
        integrators.integrator(integrator)
        return True

    def can_resume(self, checkpoint) -> bool:
        try:
            with np.load(checkpoint.path) as z:
                return {"x", "v", "x_build", "scalars"} <= set(z.files)
        except (OSError, ValueError, EOFError):
            return False

    def run(self, plan, rundir: Path, progress=None) -> RunResult:
        import numpy
        from lammpsgran.engines.base import STOP
        resume = self.resume_from.path if self.resume_from is not None else None
        timings = simulate(plan.system, plan.law, gravity=plan.gravity, dt=plan.dt,
                           steps=plan.steps, dump_every=plan.dump_every, rundir=rundir,
                           progress=progress, energy_limit=plan.energy_limit,
                           dump=plan.dump, settle_steps=plan.settle_steps,
                           settle_every=plan.settle_every,
                           integrator=plan.notes.get("integrator", integrators.DEFAULT),
                           checkpoint_every=self.checkpoint_every,
                           final_checkpoint=self.write_final_checkpoint, resume_from=resume,
                           stop=lambda: STOP.signum is not None, wall_law=plan.wall_law)
        status = timings.pop("status", "ok")
        message = timings.pop("message", "")
        return RunResult(status, message if status != "ok" else "", timings.get("steps_done"),
                         timings, {"numpy_engine": numpy.__version__})
