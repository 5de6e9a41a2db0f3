"""Checkpoints in a run directory, and cutting its outputs back to one of them.

A run with checkpoints keeps them in ``RUNDIR/checkpoint/``:

* LAMMPS: ``restart.<step>`` (LAMMPS binary restart file: positions, velocities, spins, the
  contact history of ``gran/hooke/history``, the state of ``fix move``) and
  ``forces.<step>.dump`` (``id fx fy fz [tqx tqy tqz]`` in ``%.17g``, i.e. bit exact): the
  forces and torques of that step, which a restart file does not hold and which the first
  half-step after a resume needs (:mod:`lammpsgran.engines.lammps.checkpoint`).
* NumPy engine: ``state.<step>.npz``, its whole state (positions, velocities, spins, forces,
  torques, the neighbour list and its tangential history, the step).

Both engines write one every ``checkpoint_every`` steps (:func:`interval`) and one when a run
ends normally; the NumPy engine also writes one when it is interrupted.  ``lammpsgran resume``
continues from the newest valid one: the dumps are cut back to it (:func:`truncate_outputs`),
so no frame appears twice.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

from lammpsgran.rundir.format import CONTACTS, THERMO, TRAJ

CHECKPOINT_DIR = "checkpoint"
#: runs shorter than this many steps get no periodic checkpoints under "auto" (seconds of
#: work: nothing worth saving), only the final one
AUTO_MIN_STEPS = 20_000
#: "auto" aims at this many checkpoints per run
AUTO_COUNT = 20
#: LAMMPS sorts atoms every 1000 steps (``atom_modify sort`` default); a checkpoint on a
#: multiple of it is a step where the uninterrupted run sorted and rebuilt its neighbour
#: list too, which is what makes a resume bit for bit (see engines/lammps/checkpoint.py)
SORT_EVERY = 1000

_RESTART = re.compile(r"^restart\.(\d+)$")
_FORCES = re.compile(r"^forces\.(\d+)\.dump$")
_STATE = re.compile(r"^state\.(\d+)\.npz$")


def interval(setting, steps: int) -> int:
    """Steps between periodic checkpoints for ``run.checkpoint_every = setting`` (0: none).

    ``"auto"``: a multiple of 1000 giving about 20 checkpoints, for runs of at least 20,000
    steps (shorter runs take seconds; they only get the final checkpoint)."""
    if setting == "auto":
        if steps < AUTO_MIN_STEPS:
            return 0
        return SORT_EVERY * max(1, math.ceil(steps / AUTO_COUNT / SORT_EVERY))
    return int(setting)


def enabled(setting) -> bool:
    """Whether a run keeps checkpoints at all (``run.checkpoint_every != 0``)."""
    return setting == "auto" or int(setting) > 0


@dataclass(frozen=True)
class Checkpoint:
    """One checkpoint: ``step`` and its files (``kind`` "lammps": restart + forces, "numpy":
    state)."""

    step: int
    kind: str
    files: tuple[Path, ...]

    @property
    def path(self) -> Path:
        return self.files[0]


def directory(rundir) -> Path:
    return Path(rundir) / CHECKPOINT_DIR


def list_checkpoints(rundir) -> list[Checkpoint]:
    """Complete checkpoints (both LAMMPS files present, or the NumPy state), oldest first."""
    d = directory(rundir)
    if not d.is_dir():
        return []
    restarts, forces, states = {}, {}, {}
    for p in d.iterdir():
        for pattern, store in ((_RESTART, restarts), (_FORCES, forces), (_STATE, states)):
            m = pattern.match(p.name)
            if m:
                store[int(m.group(1))] = p
    out = [Checkpoint(s, "lammps", (restarts[s], forces[s])) for s in restarts if s in forces]
    out += [Checkpoint(s, "numpy", (p,)) for s, p in states.items()]
    return sorted(out, key=lambda c: c.step)


def prune(rundir, keep: int = 2) -> None:
    """Delete all but the newest ``keep`` checkpoints, and stray files of incomplete ones."""
    cks = list_checkpoints(rundir)
    keep_files = {f for c in cks[-keep:] for f in c.files} if keep else set()
    d = directory(rundir)
    if not d.is_dir():
        return
    for p in d.iterdir():
        if (_RESTART.match(p.name) or _FORCES.match(p.name) or _STATE.match(p.name)) \
                and p not in keep_files:
            p.unlink(missing_ok=True)


def clear(rundir) -> None:
    """Remove every checkpoint file (a fresh run in this directory)."""
    d = directory(rundir)
    if d.is_dir():
        for p in d.iterdir():
            if p.is_file():
                p.unlink()


# ------------------------------------------------------------------------- truncation
_TIMESTEP = re.compile(rb"^ITEM: TIMESTEP\n(\d+)\n", re.M)


def _frame_offsets(data: bytes) -> list[tuple[int, int]]:
    return [(m.start(), int(m.group(1))) for m in _TIMESTEP.finditer(data)]


def truncate_dump(path: Path, step: int) -> int:
    """Keep the whole frames of a LAMMPS text dump with timestep <= ``step``; returns how many
    remain.  A frame cut short by a crash at the end is dropped too (it lies after ``step``
    or is incomplete; either way the resumed run writes it again)."""
    if not path.exists():
        return 0
    data = path.read_bytes()
    offsets = _frame_offsets(data)
    cut, kept = len(data), 0
    for k, (start, s) in enumerate(offsets):
        if s > step:
            cut = start
            break
        kept += 1
    else:
        # every frame is <= step: the last one must be complete (it ends where the file does)
        if offsets and not _frame_complete(data, offsets[-1][0]):
            cut, kept = offsets[-1][0], kept - 1
    if cut != len(data):
        with open(path, "r+b") as fh:
            fh.truncate(cut)
    return kept


def _frame_complete(data: bytes, start: int) -> bool:
    lines = data[start:].split(b"\n")
    try:
        n = int(lines[3])
    except (IndexError, ValueError):
        return False
    # 9 header lines, n rows, then the empty string after the final newline
    return len(lines) >= 9 + n + 1 and lines[9 + n - 1] != b"" and data.endswith(b"\n")


def truncate_thermo(path: Path, step: int, *, keep_step: bool = True,
                    final_newline: bool = True) -> int:
    """Keep the header and the rows of ``thermo.csv`` with step < ``step`` (and == ``step`` if
    ``keep_step``); drop anything unparsable.  ``final_newline=False`` leaves the last row
    without its newline: LAMMPS's ``fix print ... append`` writes a title line when it opens
    the file, and an empty title then completes the row instead of adding a blank line."""
    if not path.exists():
        return 0
    lines = path.read_text().splitlines()
    head, rows = (lines[:1] or ["step,time,ke_trans,ke_rot,pe"]), []
    for line in lines[1:]:
        first = line.split(",", 1)[0]
        try:
            s = int(first)
        except ValueError:
            continue
        if s < step or (keep_step and s == step):
            rows.append(line)
    text = "\n".join(head + rows)
    path.write_text(text + ("\n" if final_newline else ""))
    return len(rows)


def truncate_outputs(rundir, step: int, *, thermo_keep_step: bool = True,
                     thermo_final_newline: bool = True) -> dict:
    """Cut ``traj.dump``, ``contacts.dump`` and ``thermo.csv`` back to checkpoint ``step``
    (frames <= step kept); returns how many frames and rows remain."""
    rundir = Path(rundir)
    return {"traj": truncate_dump(rundir / TRAJ, step),
            "contacts": truncate_dump(rundir / CONTACTS, step),
            "thermo": truncate_thermo(rundir / THERMO, step, keep_step=thermo_keep_step,
                                      final_newline=thermo_final_newline)}
