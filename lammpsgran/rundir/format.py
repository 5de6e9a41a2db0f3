"""The run directory: the one format both engines write and every analysis reads.

::

    scene.toml      the fully resolved scene (every default filled in)
    in.lammps       the deck (the NumPy engine writes the deck it mirrors)
    manifest.json   engine, versions, seed, dt, steps, wall time, status, timings
    traj.dump       LAMMPS text dump: id type x y z vx vy vz omegaz radius mass fx fy
    contacts.dump   LAMMPS dump local: id1 id2 dist fn fnx fny ftx fty
    thermo.csv      step,time,ke_trans,ke_rot,pe

``contacts.dump`` rows: ``fn`` [N] is the signed normal force (positive repulsive), ``(fnx,
fny)`` the normal force *on* ``id1``, ``(ftx, fty)`` the tangential force on ``id1``.  LAMMPS
lists every pair inside the neighbour cutoff, so rows with no force are pairs that do not
touch; :func:`read_contacts` drops them.  Frozen wall disks are atoms, so wall contacts are
ordinary rows.  ``dist`` is the centre distance [m].
"""

from __future__ import annotations

import csv
import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

import numpy as np

TRAJ, CONTACTS, THERMO, MANIFEST, SCENE, DECK = (
    "traj.dump", "contacts.dump", "thermo.csv", "manifest.json", "scene.toml", "in.lammps")
ATOM_COLUMNS = ("id", "type", "x", "y", "z", "vx", "vy", "vz", "omegaz", "radius", "mass",
                "fx", "fy")
CONTACT_COLUMNS = ("id1", "id2", "dist", "fn", "fnx", "fny", "ftx", "fty")
THERMO_COLUMNS = ("step", "time", "ke_trans", "ke_rot", "pe")
FLOAT_FMT = "%.16e"   # full double precision: engines are compared to 1e-9 of a diameter


# ------------------------------------------------------------------------------ frames
@dataclass
class Frame:
    """One trajectory frame, rows sorted by atom id.  Arrays are (N,) or (N, 2), SI units."""

    step: int
    box: tuple[float, float, float, float]
    id: np.ndarray
    type: np.ndarray
    x: np.ndarray
    v: np.ndarray
    omega: np.ndarray
    radius: np.ndarray
    mass: np.ndarray
    f: np.ndarray


@dataclass
class ContactFrame:
    """Contacts with a non-zero force at one step; ``fn_vec``/``ft_vec`` (M, 2) act on ``id1``."""

    step: int
    id1: np.ndarray
    id2: np.ndarray
    dist: np.ndarray
    fn: np.ndarray
    fn_vec: np.ndarray
    ft_vec: np.ndarray

    @property
    def magnitude(self) -> np.ndarray:
        """|F| [N] of each contact (normal and tangential)."""
        return np.hypot(np.hypot(self.fn_vec[:, 0], self.fn_vec[:, 1]),
                        np.hypot(self.ft_vec[:, 0], self.ft_vec[:, 1]))

    def per_atom_force(self, ids: np.ndarray) -> np.ndarray:
        """Sum of contact-force magnitudes on each atom of ``ids`` (N,) [N]."""
        index = {int(a): k for k, a in enumerate(ids)}
        out = np.zeros(len(ids))
        mag = self.magnitude
        for col in (self.id1, self.id2):
            k = np.array([index.get(int(a), -1) for a in col], dtype=int)
            ok = k >= 0
            np.add.at(out, k[ok], mag[ok])
        return out


def _box_lines(box) -> str:
    xlo, xhi, ylo, yhi = box
    return (f"ITEM: BOX BOUNDS ff ff pp\n{xlo:.16e} {xhi:.16e}\n{ylo:.16e} {yhi:.16e}\n"
            f"-5.0000000000000000e-01 5.0000000000000000e-01\n")


class DumpWriter:
    """Writes ``traj.dump`` and ``contacts.dump`` exactly as the LAMMPS deck's dumps do
    (``append=True``: after the frames already there, as a resumed run does)."""

    def __init__(self, rundir: Path, append: bool = False):
        mode = "a" if append else "w"
        self.traj = open(Path(rundir) / TRAJ, mode)
        self.contacts = open(Path(rundir) / CONTACTS, mode)

    def frame(self, step: int, box, ids, types, x, v, omega, radius, mass, f) -> None:
        n = len(ids)
        zeros = np.zeros(n)
        cols = np.column_stack([x[:, 0], x[:, 1], zeros, v[:, 0], v[:, 1], zeros, omega,
                                radius, mass, f[:, 0], f[:, 1]])
        self.traj.write(f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{n}\n{_box_lines(box)}"
                        f"ITEM: ATOMS {' '.join(ATOM_COLUMNS)}\n")
        lines = [f"{int(a)} {int(t)} " + " ".join(FLOAT_FMT % c for c in row)
                 for a, t, row in zip(ids, types, cols)]
        if lines:
            self.traj.write("\n".join(lines) + "\n")

    def contact_frame(self, step: int, box, id1, id2, dist, fn, fn_vec, ft_vec) -> None:
        m = len(id1)
        self.contacts.write(f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ENTRIES\n{m}\n"
                            f"{_box_lines(box)}ITEM: ENTRIES {' '.join(CONTACT_COLUMNS)}\n")
        cols = np.column_stack([dist, fn, fn_vec[:, 0], fn_vec[:, 1], ft_vec[:, 0],
                                ft_vec[:, 1]]) if m else np.zeros((0, 6))
        lines = [f"{int(a)} {int(b)} " + " ".join(FLOAT_FMT % c for c in row)
                 for a, b, row in zip(id1, id2, cols)]
        if lines:
            self.contacts.write("\n".join(lines) + "\n")

    def flush(self) -> None:
        self.traj.flush()
        self.contacts.flush()

    def close(self) -> None:
        self.traj.close()
        self.contacts.close()


class ThermoWriter:
    """``thermo.csv``: step, time [s], translational and rotational KE and potential energy [J]."""

    def __init__(self, rundir: Path, append: bool = False):
        path = Path(rundir) / THERMO
        self.fh = open(path, "a" if append and path.exists() else "w")
        if self.fh.tell() == 0:
            self.fh.write(",".join(THERMO_COLUMNS) + "\n")

    def row(self, step, time, ke_trans, ke_rot, pe) -> None:
        self.fh.write(f"{int(step)},{time:.16e},{ke_trans:.16e},{ke_rot:.16e},{pe:.16e}\n")

    def close(self) -> None:
        self.fh.close()


# ----------------------------------------------------------------------------- readers
def _read_items(path: Path, kind: str) -> Iterator[tuple[int, tuple, list[str], list[str]]]:
    """Yield (step, box, column names, rows) for each frame of a LAMMPS text dump."""
    with open(path) as fh:
        while True:
            line = fh.readline()
            if not line:
                return
            if not line.startswith("ITEM: TIMESTEP"):
                continue
            try:
                step = int(fh.readline())
                fh.readline()
                n = int(fh.readline())
                fh.readline()
                xb = fh.readline().split()
                yb = fh.readline().split()
                fh.readline()
                header = fh.readline().split()[2:]
                rows = [fh.readline() for _ in range(n)]
            except ValueError:
                return  # a frame cut short by a crash: keep the complete ones
            if len(rows) < n or (n and not rows[-1].endswith("\n")):
                return
            yield step, (float(xb[0]), float(xb[1]), float(yb[0]), float(yb[1])), header, rows


def _table(header, rows) -> dict[str, np.ndarray]:
    if not rows:
        return {h: np.zeros(0) for h in header}
    data = np.loadtxt(rows, ndmin=2)
    return {h: data[:, k] for k, h in enumerate(header)}


def iter_frames(rundir) -> Iterator[Frame]:
    """Trajectory frames of a run directory (``traj.dump``), rows sorted by id."""
    for step, box, header, rows in _read_items(Path(rundir) / TRAJ, "ATOMS"):
        t = _table(header, rows)
        order = np.argsort(t["id"], kind="stable")
        g = {k: v[order] for k, v in t.items()}
        zeros = np.zeros(len(order))
        yield Frame(step=step, box=box, id=g["id"].astype(int), type=g["type"].astype(int),
                    x=np.column_stack([g["x"], g["y"]]), v=np.column_stack([g["vx"], g["vy"]]),
                    omega=g.get("omegaz", zeros), radius=g["radius"], mass=g["mass"],
                    f=np.column_stack([g["fx"], g["fy"]]))


def frame_steps(rundir, name: str = TRAJ) -> list[int]:
    """Timesteps of the complete frames of ``traj.dump`` (or ``contacts.dump``): a frame cut
    short by a crash is not counted, as :func:`iter_frames` does not yield it."""
    path = Path(rundir) / name
    if not path.exists():
        return []
    return [step for step, *_ in _read_items(path, "")]


def iter_contacts(rundir, keep_zero: bool = False) -> Iterator[ContactFrame]:
    """Contact frames (``contacts.dump``); pairs that do not touch are dropped.

    Rows are put in a canonical order (``id1 < id2``, sorted) so that frames from the two
    engines, or from different MPI decompositions, can be compared row by row.
    """
    for step, box, header, rows in _read_items(Path(rundir) / CONTACTS, "ENTRIES"):
        t = _table(header, rows)
        m = len(t["id1"])
        z = np.zeros(m)
        id1, id2 = t["id1"].astype(int), t["id2"].astype(int)
        fn_vec = np.column_stack([t.get("fnx", z), t.get("fny", z)])
        ft_vec = np.column_stack([t.get("ftx", z), t.get("fty", z)])
        fn = t.get("fn", z)
        swap = id1 > id2
        id1, id2 = np.where(swap, id2, id1), np.where(swap, id1, id2)
        fn_vec[swap] *= -1
        ft_vec[swap] *= -1
        keep = np.ones(m, bool) if keep_zero else (
            (fn != 0) | (ft_vec[:, 0] != 0) | (ft_vec[:, 1] != 0))
        order = np.lexsort((id2[keep], id1[keep]))
        sel = np.flatnonzero(keep)[order]
        yield ContactFrame(step=step, id1=id1[sel], id2=id2[sel], dist=t["dist"][sel],
                           fn=fn[sel], fn_vec=fn_vec[sel], ft_vec=ft_vec[sel])


def read_thermo(rundir) -> dict[str, np.ndarray]:
    """``thermo.csv`` as columns; a torn last line (crash mid-write) is ignored."""
    path = Path(rundir) / THERMO
    cols: dict[str, list[float]] = {c: [] for c in THERMO_COLUMNS}
    if not path.exists():
        return {c: np.zeros(0) for c in THERMO_COLUMNS}
    with open(path) as fh:
        reader = csv.reader(fh)
        header = next(reader, None) or list(THERMO_COLUMNS)
        for row in reader:
            if len(row) != len(header):
                continue
            try:
                vals = [float(v) for v in row]
            except ValueError:
                continue
            for h, v in zip(header, vals):
                cols.setdefault(h, []).append(v)
    return {k: np.asarray(v) for k, v in cols.items()}


def write_manifest(rundir, manifest: dict) -> None:
    path = Path(rundir) / MANIFEST
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(manifest, indent=2, sort_keys=True, default=_json_default) + "\n")
    os.replace(tmp, path)


def _json_default(o):
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, (np.floating,)):
        return float(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def read_manifest(rundir, raw: bool = False) -> dict:
    """``manifest.json``; unless ``raw``, a run whose process was killed reads as
    ``status: incomplete`` with the step and wall time it reached
    (:func:`lammpsgran.rundir.lifecycle.annotate`)."""
    path = Path(rundir) / MANIFEST
    if not path.exists():
        raise FileNotFoundError(f"{rundir} is not a run directory: no {MANIFEST}")
    manifest = json.loads(path.read_text())
    if raw:
        return manifest
    from lammpsgran.rundir.lifecycle import annotate
    return annotate(manifest, rundir)
