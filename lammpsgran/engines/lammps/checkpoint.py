"""LAMMPS checkpoints and a resume that continues bit for bit.

A checkpoint is a restart file (``restart N checkpoint/restart.*``) plus the step's forces
and torques (a ``dump custom`` of ``id fx fy fz tqx tqy tqz`` in ``%.17g``): LAMMPS's restart
files hold positions, velocities, spins, masses, radii, groups, the pair style and the
per-atom state of fixes (the ``gran/hooke/history`` shear history kept by ``fix
NEIGH_HISTORY``, the start time and original positions of ``fix move``), but not forces.

Why the forces: ``read_restart`` followed by ``run`` recomputes every force in the run's
setup from the *full-step* velocities, where the step the uninterrupted run took next uses
forces computed from the *half-step* velocities (velocity Verlet), so every dashpot differs
at first order in ``gamma dt``; for ``gran/hooke/history`` that setup also rescales the
history of every sliding contact with those velocities.  Measured on the box scene, that is
a 1e-3 N force difference on the first step, and a chaotic granular flow then forgets the
trajectory.  LAMMPS's own restart tests compare forces after ``read_restart; run 0`` to a
tolerance (1e-13 relative) for exactly this reason.  A resume here instead:

1. reads the restart file and redefines everything that is not in it (computes, dumps with
   ``append yes``, the fixes by the same IDs, so ``fix move`` takes its state back);
2. re-specifies the pair style: LAMMPS restores ``gran/hooke/history`` from the restart file
   but not every setting (``limit_damping`` is left uninitialised), and for the setup of step
   3 sets ``kt = gamma_t = 0``, so that no tangential force exists there and the Coulomb
   rescale, which would rewrite the restored history, cannot trigger;
3. ``run 0 post no``: the setup builds the neighbour list and sorts the atoms from the
   checkpoint positions -- which is what the uninterrupted run did on that step, because a
   restart step is always a re-neighbouring step in LAMMPS (``Neighbor::decide``) and, on a
   multiple of 1000, a sorting step (``atom_modify sort 1000`` by default);
4. writes the checkpoint's forces and torques back into LAMMPS's arrays, puts the real pair
   style back, has LAMMPS initialise it (:func:`reinit_command`), and ``run N upto pre no``
   continues without a second setup.

Found here, step 4's init: ``pair granular`` (Hertz-Mindlin) derives its sub-models'
constants (the Mindlin stiffness of ``tangential mindlin NULL``, the damping of
``coeff_restitution``) in LAMMPS's init, not in ``pair_coeff``, and ``run ... pre no`` skips
the init: without it the resumed Hertz-Mindlin run integrated uninitialised coefficients and
was 6e-4 m off the uninterrupted run 250 steps later (the box scene); with it, bit for bit.
``gran/hooke/history`` sets its coefficients in ``pair_coeff`` and is bit for bit either way.

In one process (the in-process engine) the result is the uninterrupted run's, bit for bit
(``tests/engines/test_resume.py`` compares the dumps byte by byte for every registered contact law).  Under
``mpiexec`` step 4 cannot run (plain ``lmp`` has no Python); :func:`half_step_setup` does the
next best in LAMMPS commands: the setup sees the half-step velocities ``v - dt/2 f/m``
(from the checkpoint's forces, as atomfile variables), so its forces are step n's to
rounding, then the full-step velocities come back.  Without that (LAMMPS's plain restart),
the box scene resumed mid-fall differs by 3e-5 m after 250 steps; with it the difference
starts at rounding level and grows only as the flow's chaos makes it.

One more trap, found here: the ID of the history fix is ``NEIGH_HISTORY_HH<k>``, ``k`` a
per-process count of pair styles created so far, and a restart file read by a pair style of
another ``k`` loses every contact's history with only the line "Unused restart file peratom
fix info" in the log.  :func:`retarget_history` rewrites the ID in a copy of the restart file.
"""

from __future__ import annotations

import re
import struct
from pathlib import Path

import numpy as np

from lammpsgran.engines.lammps.deck import split_run
from lammpsgran.rundir.checkpoint import CHECKPOINT_DIR

FORCE_COLUMNS_SPHERE = "id fx fy fz tqx tqy tqz"
FORCE_COLUMNS_ATOMIC = "id fx fy fz"
CKPT_DUMP = "lammpsgran_ckpt"

# commands whose effect a restart file already holds; everything else in the deck is redone
_RESTORED = ("boundary", "atom_style", "region", "create_box", "create_atoms", "read_data", "set",
             "mass",
             "group", "velocity")
# the settling stage before step 0 (run.settle): its chunked `run` and the `reset_timestep 0`
# after it happened before any checkpoint, and the restart holds the step
_SETTLE_ONLY = ("run", "reset_timestep")
# commands that must come before the box exists (read_restart creates it)
_BEFORE_BOX = ("units", "dimension", "atom_modify", "plugin")   # plugin: read_restart
# re-creates the pair style by name, so a style from a plugin must be loaded first
_HISTORY = re.compile(rb"NEIGH_HISTORY_HH(\d+)")
NEXT_PRINT = "lammpsgran_next_print"


def is_sphere(deck: str) -> bool:
    """Whether the deck declares ``atom_style sphere`` (atoms with radii, spins and
    torques; a deck without it has no torques to checkpoint)."""
    return re.search(r"^atom_style\s+sphere\b", deck, re.M) is not None


def force_columns(deck: str) -> str:
    """The columns of a checkpoint's forces dump: :data:`FORCE_COLUMNS_SPHERE` (forces and
    torques) for an ``atom_style sphere`` deck, else :data:`FORCE_COLUMNS_ATOMIC`."""
    return FORCE_COLUMNS_SPHERE if is_sphere(deck) else FORCE_COLUMNS_ATOMIC


def periodic_commands(deck: str, every: int, delay: int | None = None) -> str:
    """Restart files and the forces beside them every ``every`` steps (``delay``: none
    before that step, so a resume does not overwrite the checkpoint it started from)."""
    if every <= 0:
        return ""
    d = f" delay {delay}" if delay else ""
    return (f"# lammpsgran: a checkpoint every {every} steps (restart file + forces, torques)\n"
            f"restart         {every} {CHECKPOINT_DIR}/restart.*\n"
            f"dump            {CKPT_DUMP} all custom {every} {CHECKPOINT_DIR}/forces.*.dump "
            f"{force_columns(deck)}\n"
            f"dump_modify     {CKPT_DUMP} sort id format float %.17g{d}\n")


def final_commands(deck: str) -> str:
    """The end state as a checkpoint (``lammpsgran resume`` extends a finished run from it)."""
    return (f"write_restart   {CHECKPOINT_DIR}/restart.*\n"
            f"write_dump      all custom {CHECKPOINT_DIR}/forces.*.dump {force_columns(deck)} "
            f"modify sort id format float %.17g\n")


REINIT_SCRATCH = f"{CHECKPOINT_DIR}/reinit.restart"


def reinit_command() -> str:
    """A command that runs LAMMPS's init (``lmp->init()``: every pair style's ``init_style``
    and ``init_one``) without a setup or a force evaluation: ``write_restart`` to a scratch
    file (:data:`REINIT_SCRATCH`, deleted after), which also re-applies the periodic
    boundaries and rebuilds the atom map -- a no-op on a state a setup has just built."""
    return f"write_restart   {REINIT_SCRATCH}"


def pair_lines(deck: str) -> list[str]:
    """The deck's ``pair_style`` and ``pair_coeff`` lines, in deck order."""
    return [l for l in deck.splitlines() if re.match(r"^pair_(style|coeff)\b", l)]


RESUME_SETUP = re.compile(r"^#\s*lammpsgran resume setup\b[^\n]*\n((?:#   \S[^\n]*\n?)+)", re.M)


def frictionless_setup_pair(deck: str) -> list[str]:
    """The pair commands the setup of a resumed run evaluates its forces with, as the law's
    LAMMPS rendering wrote them into the deck
    (``resume_setup`` of :class:`~lammpsgran.engines.lammps.styles.PairLines`: for ``gran/hooke/history`` a ``pair_style`` with ``kt = gamma_t
    = 0``, for ``pair granular`` ``pair_coeff`` lines with no tangential stiffness or
    dashpot, so that no tangential force exists and the setup's Coulomb rescale leaves the
    restored history alone), or [] for a law without history."""
    m = RESUME_SETUP.search(deck)
    if not m:
        return []
    return [line[1:].strip() for line in m.group(1).splitlines() if line.strip()]


def before_box_lines(deck: str) -> list[str]:
    """The deck's commands that must come before ``read_restart`` (units, dimension,
    atom_modify, and the ``plugin load`` of a pair style from a plugin, which the restart
    names): the resume's setup and the probe that checks a checkpoint both run them first."""
    head, _ = split_run(deck)
    return [line for line in head.splitlines() if line.split() and
            line.split()[0] in _BEFORE_BOX]


def resume_decks(deck: str, restart: str, step: int, total: int) -> tuple[str, str]:
    """(setup, run) parts of the deck continuing from ``restart`` (checkpoint ``step``) to
    step ``total``: the setup part ends before ``run 0``; the run part is ``run total upto``
    and what follows it."""
    head, tail = split_run(deck)
    before, body = [], []
    for line in head.splitlines():
        w = line.split()
        if not w or w[0].startswith("#"):
            body.append(line)
            continue
        if w[0] in _BEFORE_BOX:
            before.append(line)
            continue
        if w[0] in _RESTORED or w[0] in _SETTLE_ONLY:
            continue
        if w[0] == "fix" and len(w) > 4 and w[3] == "print" and w[4].isdigit():
            # append after the rows kept (the checkpoint's own row included); an empty title
            # completes the last kept row, which truncate_outputs left without its newline
            # (fix print writes a title when it opens the file); and print on the same steps
            # but not in the setup of the resumed step, whose row is already there
            every = int(w[4])
            body.append(f"variable        {NEXT_PRINT} equal (floor(step/{every})+1)*{every}")
            line = line.replace(f" print {every} ", f" print v_{NEXT_PRINT} ", 1)
            line = re.sub(r"\sfile\s+(\S+)", r" append \1", line)
            line = re.sub(r'\stitle\s+"[^"]*"', ' title ""', line)
        body.append(line)
        if w[0] == "dump":
            body.append(f"dump_modify     {w[1]} append yes delay {step + 1}")
    run = re.sub(r"^run\s+\d+\s*$", f"run             {total} upto", tail.strip("\n"),
                 flags=re.M)
    setup = "\n".join([*before, f"read_restart    {restart}", *body]) + "\n"
    return setup, run + "\n"


def half_step_setup(deck: str, forces: np.ndarray, step: int, directory: Path) -> tuple[str, str]:
    """Commands for a resume without Python (plain ``lmp`` under mpiexec): (before ``run 0``,
    after it).  Before: the free disks' velocities and spins go back half a step, ``v(n) -
    dt/2 f(n)/m`` (and ``omega - dt/2 torque / I``), from the checkpoint's forces written as
    atomfile variables, so that the setup's force evaluation sees the velocities the
    uninterrupted run's evaluation of step n saw; the full-step values are stashed
    (``fix store/state 0``).  After: they are put back, and ``run N upto pre no`` goes on with
    the setup's forces -- those of step n to rounding, the history of sliding contacts
    rescaled at most by a rounding error."""
    sphere = is_sphere(deck)
    names = ["fx", "fy"] + (["tz"] if sphere else [])
    cols = [0, 1] + ([5] if sphere else [])
    ids = np.arange(1, len(forces))          # the decks number atoms 1..N
    before = ["variable        lammpsgran_dtf equal 0.5*dt"]
    for name, col in zip(names, cols):
        path = Path(directory) / f"{name}.{step}.atomfile"
        rows = "\n".join(f"{i} {float(forces[i, col])!r}" for i in ids)
        path.write_text(f"# {name} of checkpoint step {step} (lammpsgran)\n{len(ids)}\n{rows}\n")
        before.append(f"variable        lammpsgran_{name} atomfile {CHECKPOINT_DIR}/{path.name}")
    stash = "vx vy omegaz" if sphere else "vx vy"
    before.append(f"fix             lammpsgran_stash all store/state 0 {stash}")
    before.append("variable        lammpsgran_vxh atom vx-(v_lammpsgran_dtf/mass)*v_lammpsgran_fx")
    before.append("variable        lammpsgran_vyh atom vy-(v_lammpsgran_dtf/mass)*v_lammpsgran_fy")
    setv = "set             group free vx v_lammpsgran_vxh vy v_lammpsgran_vyh"
    after = ["variable        lammpsgran_vx0 atom f_lammpsgran_stash[1]",
             "variable        lammpsgran_vy0 atom f_lammpsgran_stash[2]"]
    reset = "set             group free vx v_lammpsgran_vx0 vy v_lammpsgran_vy0"
    if sphere:
        # fix nve/sphere disc: I = m r^2 / 2
        # (spins are not atom vectors of a variable formula: the stash holds them)
        before.append("variable        lammpsgran_wzh atom f_lammpsgran_stash[3]-(v_lammpsgran_dtf/"
                      "(0.5*mass*radius*radius))*v_lammpsgran_tz")
        setv += " omega 0.0 0.0 v_lammpsgran_wzh"
        after.append("variable        lammpsgran_wz0 atom f_lammpsgran_stash[3]")
        reset += " omega 0.0 0.0 v_lammpsgran_wz0"
    return "\n".join(before + [setv]) + "\n", "\n".join(after + [reset]) + "\n"


def history_instances(raw: bytes) -> set[int]:
    """The numbers ``k`` of every ``NEIGH_HISTORY_HH<k>`` fix ID in the restart file ``raw``
    (empty: no contact history is stored; see :func:`retarget_history`)."""
    return {int(m.group(1)) for m in _HISTORY.finditer(raw)}


def retarget_history(raw: bytes, instance: int) -> bytes:
    """The restart file ``raw`` with its history fix renamed ``NEIGH_HISTORY_HH<instance>``.
    Fix IDs are stored as ``int length`` + NUL-terminated text in the file's sequential
    MODIFY section (no offsets point past them), so a rename of another length is safe."""
    new = b"NEIGH_HISTORY_HH%d" % instance
    for k in history_instances(raw):
        old = b"NEIGH_HISTORY_HH%d" % k
        raw = raw.replace(struct.pack("i", len(old) + 1) + old + b"\0",
                          struct.pack("i", len(new) + 1) + new + b"\0")
    return raw


def read_forces(path: Path, natoms: int | None = None) -> np.ndarray:
    """``forces.<step>.dump`` as an (max id + 1, 3 or 6) array indexed by atom id
    (fx fy fz [tqx tqy tqz]); raises ValueError if the file is cut short."""
    lines = Path(path).read_text().splitlines()
    if len(lines) < 9:
        raise ValueError(f"{path}: cut short")
    n = int(lines[3])
    rows = lines[9:9 + n]
    if len(rows) != n or (natoms is not None and n != natoms):
        raise ValueError(f"{path}: {len(rows)} of {natoms or n} atoms")
    data = np.array([[float(v) for v in r.split()] for r in rows])
    ids = data[:, 0].astype(int)
    out = np.zeros((ids.max() + 1, data.shape[1] - 1))
    out[ids] = data[:, 1:]
    return out
