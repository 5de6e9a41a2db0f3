"""Checkpoints in a run directory, and cutting its outputs back to one of them.

A run with checkpoints keeps them in ``RUNDIR/checkpoint/``.  A checkpoint is the files of
one step, each named ``<part>.<step>`` or ``<part>.<step>.<ext>``; which parts make a whole
checkpoint is the engine's to say (its ``checkpoint_parts``: LAMMPS's restart file and the
forces beside it, the NumPy engine's whole state; :mod:`lammpsgran.engines`), so this module
knows no engine's file names: :func:`list_checkpoints` groups the files by step and keeps
the groups that hold every part asked for.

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

from lammpsgran.rundir.format import THERMO, dump_files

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

#: ``<part>.<step>`` or ``<part>.<step>.<ext>``: one file of a checkpoint
_PART = re.compile(r"^([A-Za-z][A-Za-z0-9_]*)\.(\d+)(\.[A-Za-z0-9]+)?$")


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
    """One checkpoint: ``step`` and its files, in the order of the parts asked for (the
    engine's ``checkpoint_parts``); ``kind`` names its parts (``"restart+forces"``)."""

    step: int
    kind: str
    files: tuple[Path, ...]

    @property
    def path(self) -> Path:
        return self.files[0]


def directory(rundir) -> Path:
    return Path(rundir) / CHECKPOINT_DIR


def _groups(rundir) -> dict[int, dict[str, Path]]:
    d = directory(rundir)
    out: dict[int, dict[str, Path]] = {}
    if not d.is_dir():
        return out
    for p in d.iterdir():
        m = _PART.match(p.name)
        if m and p.is_file():
            out.setdefault(int(m.group(2)), {})[m.group(1)] = p
    return out


def list_checkpoints(rundir, parts: tuple[str, ...] | None = None) -> list[Checkpoint]:
    """Complete checkpoints, oldest first: the steps whose files hold every one of ``parts``
    (an engine's ``checkpoint_parts``); ``parts`` None: every step with files, whatever they
    are (how far a run's checkpoints reach, engine unknown)."""
    out = []
    for step, files in _groups(rundir).items():
        names = tuple(parts) if parts is not None else tuple(sorted(files))
        if all(n in files for n in names) and names:
            out.append(Checkpoint(step, "+".join(names), tuple(files[n] for n in names)))
    return sorted(out, key=lambda c: c.step)


def prune(rundir, parts: tuple[str, ...], keep: int = 2) -> None:
    """Delete all but the newest ``keep`` checkpoints of ``parts``, and the files of every
    other step (the parts of checkpoints cut short, or of another engine's)."""
    cks = list_checkpoints(rundir, parts)
    keep_files = {f for c in cks[-keep:] for f in c.files} if keep else set()
    for files in _groups(rundir).values():
        for f in files.values():
            if f not in keep_files:
                f.unlink(missing_ok=True)


def clear(rundir) -> None:
    """Remove every checkpoint file (a fresh run in this directory)."""
    d = directory(rundir)
    if d.is_dir():
        for p in d.iterdir():
            if p.is_file():
                p.unlink()


# ------------------------------------------------------------------------- truncation
#: header lines of a LAMMPS text dump frame (``dump custom`` and ``dump local`` alike):
#: ITEM: TIMESTEP, step, ITEM: NUMBER OF ..., n, ITEM: BOX BOUNDS, 3 bound lines, ITEM: ...
_HEADER_LINES = 9
_CHUNK = 1 << 20


def _take_lines(fh, n: int, out) -> int | None:
    """Read ``n`` lines of ``fh`` (a buffered binary reader) block by block, handing each
    block to ``out(bytes)``; returns the bytes read, or None when the file ends first."""
    size = 0
    while n > 0:
        buf = fh.peek(_CHUNK)
        if not buf:
            return None
        c = buf.count(b"\n")
        if c >= n:
            pos = -1
            for _ in range(n):
                pos = buf.index(b"\n", pos + 1)
            buf = buf[:pos + 1]
        fh.read(len(buf))
        out(buf)
        size += len(buf)
        n -= min(c, n)
    return size


def _discard(block: bytes) -> None:
    pass


def _whole_frames(fh, step: int, out=None) -> tuple[int, int, bool]:
    """Read the frames of a dump from ``fh`` while they are complete and their timestep is
    <= ``step``, one frame in memory at a time (written to ``out`` when given, once whole).
    Returns (frames kept, bytes they take, whether that is everything: the file ended right
    after them)."""
    kept = size = 0
    while True:
        head = [fh.readline() for _ in range(_HEADER_LINES)]
        if not head[0]:
            return kept, size, True
        try:
            if not head[0].startswith(b"ITEM: TIMESTEP") or not head[-1].endswith(b"\n"):
                raise ValueError
            s, n = int(head[1]), int(head[3])
        except ValueError:                 # a header cut short by a crash
            return kept, size, False
        if s > step:
            return kept, size, False
        body: list[bytes] = []
        got = _take_lines(fh, n, body.append if out is not None else _discard)
        if got is None:                    # rows cut short
            return kept, size, False
        if out is not None:
            out.write(b"".join(head))
            for block in body:
                out.write(block)
        kept += 1
        size += sum(len(h) for h in head) + got


def truncate_dump(path: Path, step: int) -> int:
    """Keep the whole frames of a LAMMPS text dump, plain or gzipped, with timestep <=
    ``step``; returns how many remain.  A frame cut short by a crash at the end is dropped
    too (it lies after ``step`` or is incomplete; either way the resumed run writes it again).

    The file is streamed, never read whole.  A plain dump is truncated in place.  A gzipped
    one is rewritten (through a temporary file) as one finished gzip member holding those
    frames, so that what the resumed run appends -- a new member, as LAMMPS's ``dump
    custom/gz ... append yes`` and Python's ``gzip`` write one -- follows a complete stream:
    appended to a killed writer's unfinished member it would be unreadable to every reader
    (issue 18).  A gzip dump that holds only such frames and ends cleanly is left as it is."""
    from lammpsgran.rundir.format import _open_read
    path = Path(path)
    if not path.exists():
        return 0
    if path.suffix != ".gz":
        with open(path, "r+b", buffering=_CHUNK) as fh:
            kept, size, whole = _whole_frames(fh, step)
            if not whole:
                fh.truncate(size)
        return kept
    with _open_read(path) as fh:
        kept, size, whole = _whole_frames(fh, step)
        torn = fh.raw.cut               # the gzip stream ended inside a member
    if whole and not torn:
        return kept
    import gzip
    import os
    tmp = path.with_name(path.name + ".tmp")
    # level 6, as the dump writers (format.DumpWriter, LAMMPS's custom/gz) use
    with _open_read(path) as src, gzip.open(tmp, "wb", compresslevel=6) as dst:
        left = size
        while left:
            block = src.read(min(left, _CHUNK))
            if not block:
                raise OSError(f"{path}: shorter on a second read ({size - left} of {size} "
                              "bytes); was it written to meanwhile?")
            dst.write(block)
            left -= len(block)
    os.replace(tmp, path)
    return kept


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
    """Cut the dumps (``traj.dump``, ``contacts.dump``, plain or gzipped) and ``thermo.csv``
    back to checkpoint ``step`` (frames <= step kept); returns how many frames and rows
    remain (keys ``traj.dump``/``traj.dump.gz``..., ``thermo``)."""
    rundir = Path(rundir)
    out = {p.name: truncate_dump(p, step) for p in dump_files(rundir)}
    out["thermo"] = truncate_thermo(rundir / THERMO, step, keep_step=thermo_keep_step,
                                    final_newline=thermo_final_newline)
    return out


def remove_outputs(rundir) -> None:
    """Delete the dumps (plain or gzipped) and ``thermo.csv``: a resume that found no usable
    checkpoint starts over."""
    rundir = Path(rundir)
    for p in (*dump_files(rundir), rundir / THERMO):
        p.unlink(missing_ok=True)
